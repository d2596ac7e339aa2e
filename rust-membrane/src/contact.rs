//! The short-range repulsion between membranes and between a membrane and the wall
//! (`[contact]`, docs/PHYSICS.md §10), and the check that membranes have not crossed.
//!
//! # Model: the harmonic soft-sphere potential
//!
//! A pair of points at distance `r` holds the energy `φ(r) = (k/2)(d − r)²` for `r < d` and 0
//! beyond (range `d`, strength `k` in N/m², energy per unit depth); the pair force `k(d − r)`
//! (N/m) pushes the points apart along the line joining them and vanishes continuously at
//! `r = d`. It acts between every node of one membrane and every node of another, and
//! between a node and the wall `y = H(x)` through the vertical gap `g = H(x) − y` (the normal
//! distance times `√(1 + H′²)`: ≤ 2 % more for the paper's wall), so it is exactly `−∇` of
//! the energy
//!
//! ```text
//! E = Σ_{A<B} Σ_{i∈A, j∈B} w_i w_j [φ(|X_i − X_j|) + φ(|X_i − X̄_j|)]
//!   + Σ_i w_i [φ(H(x_i) − y_i) + φ(H(x_i) + y_i)]
//! ```
//!
//! **Half domain.** Each membrane is a half ring whose lower half is the mirror image
//! (`X̄ = (x, −y)`); `E` is half the energy of the mirrored full rings, as the elastic energy
//! is: the mirror terms `X̄_j` and the lower wall `y = −H` are the lower halves' pairs, and
//! `w_i = ½` at a node on the axis (its own mirror image), 1 elsewhere. The forces are then
//! the full rings' on interior nodes and half of them on the axis nodes, whose `y`-component
//! is dropped (Eq. 15), like the membrane forces (crate doc). Between two membranes the forces
//! are equal and opposite pair by pair (no net force), and they are zero beyond the range.
//!
//! **Full domain.** Each membrane is a closed ring ([`crate::FullRing`]) and there is no
//! mirror: `E = Σ_{A<B} Σ_{i∈A, j∈B} φ(|X_i − X_j|) + Σ_i [φ(H(x_i) − y_i) + φ(H(x_i) + y_i)]`,
//! every weight 1, the second wall term the real lower wall `y = −H(x)` (gap `H + y`). For a
//! capsule on the axis whose ring is the mirrored half ring this is twice the half domain's
//! `E`, so the forces on the ring are the half ring's on the upper nodes (and their mirror
//! images below), the full force on the axis nodes: the two domains push the same way.
//! [`Repulsion::forces_of`], [`Repulsion::energy_of`] and [`crossing_of`] take the
//! [`RingKind`].
//!
//! # Crossing
//!
//! [`crossing`] tells whether two half rings (each closed along the axis) intersect: a
//! segment of one crossing a segment of the other, or a node of one inside the other. The run
//! stops with a named error when it happens despite the repulsion.

use crate::RingKind;
use nalgebra::Vector2;

/// The wall `y = H(x)` as the repulsion needs it.
pub trait Wall {
    /// `H(x)` (m).
    fn height(&self, x: f64) -> f64;
    /// `dH/dx`.
    fn slope(&self, x: f64) -> f64;
}

impl Wall for capsule_case::channel::Channel {
    fn height(&self, x: f64) -> f64 {
        capsule_case::channel::Channel::height(self, x)
    }
    fn slope(&self, x: f64) -> f64 {
        capsule_case::channel::Channel::slope(self, x)
    }
}

/// The harmonic repulsion of range `d` (m) and strength `k` (N/m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repulsion {
    pub range: f64,
    pub strength: f64,
}

impl Repulsion {
    /// The case's repulsion; `None` for `contact.model = "none"`.
    pub fn from_case(c: &capsule_case::case::Contact) -> Option<Self> {
        match c.model {
            capsule_case::case::ContactModel::Harmonic => Some(Repulsion {
                range: c.range,
                strength: c.strength,
            }),
            capsule_case::case::ContactModel::None => None,
        }
    }

    /// `φ(r)` (J/m).
    pub fn potential(&self, r: f64) -> f64 {
        if r < self.range {
            0.5 * self.strength * (self.range - r) * (self.range - r)
        } else {
            0.0
        }
    }

    /// `−φ′(r) = k(d − r)` for `r < d`, else 0 (N/m).
    pub fn pair_force(&self, r: f64) -> f64 {
        if r < self.range {
            self.strength * (self.range - r)
        } else {
            0.0
        }
    }

    /// The energy `E` of the module doc (J/m) of the half rings `rings` and the wall.
    pub fn energy(&self, rings: &[&[Vector2<f64>]], wall: Option<&dyn Wall>) -> f64 {
        self.energy_of(RingKind::Half, rings, wall)
    }

    /// The energy `E` (J/m) of `rings`, all of kind `kind` (module doc), and the wall.
    pub fn energy_of(
        &self,
        kind: RingKind,
        rings: &[&[Vector2<f64>]],
        wall: Option<&dyn Wall>,
    ) -> f64 {
        let mut e = 0.0;
        for (b, xb) in rings.iter().enumerate() {
            for xa in &rings[..b] {
                for (i, p) in xa.iter().enumerate() {
                    for (j, q) in xb.iter().enumerate() {
                        let w = weight(kind, xa.len(), i) * weight(kind, xb.len(), j);
                        e += w * self.potential((p - q).norm());
                        if kind == RingKind::Half {
                            let mirror = Vector2::new(q.x, -q.y);
                            e += w * self.potential((p - mirror).norm());
                        }
                    }
                }
            }
            if let Some(wall) = wall {
                for (i, p) in xb.iter().enumerate() {
                    let h = wall.height(p.x);
                    e += weight(kind, xb.len(), i)
                        * (self.potential(h - p.y) + self.potential(h + p.y));
                }
            }
        }
        e
    }

    /// `−∇E` on every node of every half ring (N/m), `y` dropped on the axis nodes. Only
    /// pairs within the range add anything (a ring far from everything gets exact zeros).
    pub fn forces(
        &self,
        rings: &[&[Vector2<f64>]],
        wall: Option<&dyn Wall>,
    ) -> Vec<Vec<Vector2<f64>>> {
        self.forces_of(RingKind::Half, rings, wall)
    }

    /// `−∇E` on every node of `rings`, all of kind `kind` (N/m): for half rings with the
    /// mirror images and `y` dropped on the axis nodes, for closed rings without either.
    pub fn forces_of(
        &self,
        kind: RingKind,
        rings: &[&[Vector2<f64>]],
        wall: Option<&dyn Wall>,
    ) -> Vec<Vec<Vector2<f64>>> {
        let mut f: Vec<Vec<Vector2<f64>>> = rings
            .iter()
            .map(|x| vec![Vector2::zeros(); x.len()])
            .collect();
        let boxes: Vec<(Vector2<f64>, Vector2<f64>)> =
            rings.iter().map(|x| bounds(kind, x)).collect();
        let images: &[bool] = match kind {
            RingKind::Half => &[false, true],
            RingKind::Closed => &[false],
        };
        for b in 0..rings.len() {
            for a in 0..b {
                // Mirror images lie within the box mirrored: half rings' boxes span ±max|y|.
                if !near(&boxes[a], &boxes[b], self.range) {
                    continue;
                }
                let (xa, xb) = (rings[a], rings[b]);
                for (i, p) in xa.iter().enumerate() {
                    for (j, q) in xb.iter().enumerate() {
                        let w = weight(kind, xa.len(), i) * weight(kind, xb.len(), j);
                        for &mirror in images {
                            let q_image = if mirror { Vector2::new(q.x, -q.y) } else { *q };
                            let d = p - q_image;
                            let r = d.norm();
                            if r >= self.range || r == 0.0 {
                                continue;
                            }
                            let push = d * (w * self.pair_force(r) / r);
                            f[a][i] += push;
                            f[b][j] -= if mirror {
                                Vector2::new(push.x, -push.y)
                            } else {
                                push
                            };
                        }
                    }
                }
            }
        }
        if let Some(wall) = wall {
            for (ring, x) in rings.iter().enumerate() {
                for (i, p) in x.iter().enumerate() {
                    let (h, s) = (wall.height(p.x), wall.slope(p.x));
                    let w = weight(kind, x.len(), i);
                    // g⁺ = H − y (upper wall), g⁻ = H + y (the lower wall: the mirror image's
                    // upper wall for a half ring, the real wall y = −H for a closed one).
                    for (g, dy) in [(h - p.y, -1.0), (h + p.y, 1.0)] {
                        if g < self.range {
                            f[ring][i] += Vector2::new(s, dy) * (w * self.pair_force(g));
                        }
                    }
                }
            }
        }
        if kind == RingKind::Half {
            for fr in &mut f {
                if let Some(last) = fr.len().checked_sub(1) {
                    fr[0].y = 0.0;
                    fr[last].y = 0.0;
                }
            }
        }
        f
    }
}

/// `½` at the two axis nodes of a half ring, 1 elsewhere (and everywhere on a closed ring).
fn weight(kind: RingKind, n: usize, i: usize) -> f64 {
    if kind == RingKind::Half && (i == 0 || i + 1 == n) {
        0.5
    } else {
        1.0
    }
}

/// The bounding box of a half ring with its mirror image (`x` range and `y` from `−max|y|` to
/// `max|y|`), or of a closed ring.
fn bounds(kind: RingKind, x: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let mut lo = Vector2::repeat(f64::INFINITY);
    let mut hi = Vector2::repeat(f64::NEG_INFINITY);
    for p in x {
        lo.x = lo.x.min(p.x);
        hi.x = hi.x.max(p.x);
        match kind {
            RingKind::Half => hi.y = hi.y.max(p.y.abs()),
            RingKind::Closed => {
                lo.y = lo.y.min(p.y);
                hi.y = hi.y.max(p.y);
            }
        }
    }
    if kind == RingKind::Half {
        lo.y = -hi.y;
    }
    (lo, hi)
}

fn near(a: &(Vector2<f64>, Vector2<f64>), b: &(Vector2<f64>, Vector2<f64>), gap: f64) -> bool {
    a.0.x - gap <= b.1.x && b.0.x - gap <= a.1.x && a.0.y - gap <= b.1.y && b.0.y - gap <= a.1.y
}

/// Where two half rings `a` and `b` (each closed along the axis from its last node back to
/// its first) cross: the first point found of a segment of `a` crossing a segment of `b`, or
/// of a node of one strictly inside the other; `None` if they are apart.
pub fn crossing(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    crossing_of(RingKind::Half, a, b)
}

/// [`crossing`] for rings of kind `kind`: a closed ring's segments include the closing one
/// from its last node to its first, and a node is inside it wherever it is (a half ring's
/// polygon is closed along the axis, and a node on the axis is on its boundary).
pub fn crossing_of(kind: RingKind, a: &[Vector2<f64>], b: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    if !near(&bounds(kind, a), &bounds(kind, b), 0.0) {
        return None;
    }
    let segments = |x: &[Vector2<f64>]| -> Vec<(Vector2<f64>, Vector2<f64>)> {
        let mut s: Vec<_> = x.windows(2).map(|w| (w[0], w[1])).collect();
        if kind == RingKind::Closed && x.len() > 2 {
            s.push((x[x.len() - 1], x[0]));
        }
        s
    };
    let (sa, sb) = (segments(a), segments(b));
    for &(p0, p1) in &sa {
        for &(q0, q1) in &sb {
            if let Some(p) = segments_cross(p0, p1, q0, q1) {
                return Some(p);
            }
        }
    }
    let inside = |p: &Vector2<f64>, ring: &[Vector2<f64>]| {
        (kind == RingKind::Closed || p.y > 0.0) && encloses(ring, p)
    };
    a.iter()
        .find(|p| inside(p, b))
        .or_else(|| b.iter().find(|p| inside(p, a)))
        .copied()
}

/// The proper intersection of segments `p0p1` and `q0q1` (each strictly crosses the other's
/// line), if any.
fn segments_cross(
    p0: Vector2<f64>,
    p1: Vector2<f64>,
    q0: Vector2<f64>,
    q1: Vector2<f64>,
) -> Option<Vector2<f64>> {
    let cross = |a: Vector2<f64>, b: Vector2<f64>| a.x * b.y - a.y * b.x;
    let (r, s) = (p1 - p0, q1 - q0);
    let d1 = cross(r, q0 - p0);
    let d2 = cross(r, q1 - p0);
    let d3 = cross(s, p0 - q0);
    let d4 = cross(s, p1 - q0);
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        let t = d3 / (d3 - d4);
        Some(p0 + r * t)
    } else {
        None
    }
}

/// Whether `p` is inside the polygon of the ring (a half ring's closed along the axis, a
/// closed ring's by its closing segment: the same wrap from the last node to the first;
/// even–odd rule).
fn encloses(ring: &[Vector2<f64>], p: &Vector2<f64>) -> bool {
    let n = ring.len();
    let mut inside = false;
    for k in 0..n {
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}
