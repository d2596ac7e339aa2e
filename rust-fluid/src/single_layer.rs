//! The free-space Stokes single layer of a membrane: the exact velocity, pressure and velocity
//! gradient that a line load on closed polygons makes in an unbounded 2-D Stokes fluid. It is
//! the singular part of the sharp-interface reference fluid ([`crate::solver::sharp`]), where
//! the channel's walls are added by a smooth finite-element correction.
//!
//! **The Stokeslet** (2-D, Pozrikidis 1992, §2.2): a point force `F` at `y` in a fluid of
//! viscosity `μ`, `−μΔu + ∇p = F δ(x − y)`, `∇·u = 0`, gives
//!
//! ```text
//! u_i = G_ij F_j / (4πμ),   G_ij(r) = −δ_ij ln r + r_i r_j / r²,   p = F·r / (2π r²),   r = x − y.
//! ```
//!
//! **The line load** is the membrane's Eq. 18 nodal forces over their arc shares, `f_k =
//! F_k/Δs_k` (N/m²; a line force per length), linear along each segment of the closed polygon.
//! Its single layer `u(x) = (1/4πμ) ∮ G(x − y) f(y) ds_y` is continuous across the membrane,
//! with the jumps `[p] = f·n` and `μ[∂u/∂n] = −(f·τ)τ` that no immersed boundary of finite
//! width can hold (docs/STUDIES.md §3, "Where the first order comes from").
//!
//! **Quadrature.** On a node of the polygon (a membrane velocity) the two segments that meet
//! there are integrated exactly: `r` is along the segment, so `r r/r² = t t`, and the
//! logarithm against a linear density has a closed form. Every other segment, and every
//! target off the polygon, is integrated with 10-point Gauss–Legendre on pieces split in halves
//! until each is no longer than its distance to the target, which keeps the logarithm's
//! nearest singularity outside the rule's convergence ellipse (relative error below 1e-11).
//! The result is second order in the segment length, the order of the polygon and of the
//! linear density.

use std::f64::consts::PI;

/// 10-point Gauss–Legendre on [0, 1]: nodes and weights.
const GAUSS_10: [(f64, f64); 10] = {
    const X: [f64; 5] = [
        0.148_874_338_981_631_2,
        0.433_395_394_129_247_2,
        0.679_409_568_299_024_4,
        0.865_063_366_688_984_5,
        0.973_906_528_517_171_7,
    ];
    const W: [f64; 5] = [
        0.295_524_224_714_752_9,
        0.269_266_719_309_996_4,
        0.219_086_362_515_982,
        0.149_451_349_150_580_6,
        0.066_671_344_308_688_1,
    ];
    let mut out = [(0.0, 0.0); 10];
    let mut k = 0;
    while k < 5 {
        out[2 * k] = (0.5 - 0.5 * X[k], 0.5 * W[k]);
        out[2 * k + 1] = (0.5 + 0.5 * X[k], 0.5 * W[k]);
        k += 1;
    }
    out
};

/// Deepest halving of a segment before a target is declared on it.
const MAX_DEPTH: usize = 40;

/// A closed polygon with a line load at its nodes: segment `k` joins node `k` to `k + 1 mod N`.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedPolygon {
    /// Node positions (m).
    pub points: Vec<[f64; 2]>,
    /// The line load at each node (N/m², force per length), linear along the segments.
    pub density: Vec<[f64; 2]>,
}

/// What the single layer gives at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Field {
    /// Velocity (m/s).
    pub velocity: [f64; 2],
    /// Pressure (Pa).
    pub pressure: f64,
    /// `∂u_i/∂x_j` (1/s).
    pub gradient: [[f64; 2]; 2],
}

/// The single layer of a set of loaded closed polygons in a fluid of viscosity `μ`.
#[derive(Clone, Debug)]
pub struct SingleLayer {
    polygons: Vec<LoadedPolygon>,
    viscosity: f64,
}

/// Which kernels a quadrature evaluates.
#[derive(Clone, Copy, PartialEq)]
enum Need {
    Velocity,
    All,
}

impl SingleLayer {
    /// Panics if a polygon has fewer than 3 nodes or its densities do not match its nodes
    /// (a programming error: the callers build both from one membrane).
    pub fn new(polygons: Vec<LoadedPolygon>, viscosity: f64) -> Self {
        for p in &polygons {
            assert!(p.points.len() >= 3, "a closed polygon needs 3 nodes");
            assert_eq!(p.points.len(), p.density.len(), "one density per node");
        }
        SingleLayer {
            polygons,
            viscosity,
        }
    }

    pub fn polygons(&self) -> &[LoadedPolygon] {
        &self.polygons
    }

    /// Velocity (m/s) at node `k` of polygon `p`: the two segments meeting there exactly,
    /// the rest by quadrature.
    pub fn velocity_at_node(&self, p: usize, k: usize) -> [f64; 2] {
        let x = self.polygons[p].points[k];
        let mut acc = Field::default();
        for (q, poly) in self.polygons.iter().enumerate() {
            let n = poly.points.len();
            for s in 0..n {
                let (a, b) = (s, (s + 1) % n);
                if q == p && (a == k || b == k) {
                    let (near, far) = if a == k { (a, b) } else { (b, a) };
                    endpoint_log(poly, near, far, &mut acc);
                } else {
                    segment(poly, a, b, x, Need::Velocity, &mut acc);
                }
            }
        }
        self.scaled(acc).velocity
    }

    /// Velocity, pressure and velocity gradient at a point `x` off the polygons (m). A point
    /// on a polygon (closer than round-off to a segment) panics: the field is not defined
    /// there by this rule (use [`SingleLayer::velocity_at_node`]).
    pub fn field(&self, x: [f64; 2]) -> Field {
        let mut acc = Field::default();
        for poly in &self.polygons {
            let n = poly.points.len();
            for s in 0..n {
                segment(poly, s, (s + 1) % n, x, Need::All, &mut acc);
            }
        }
        self.scaled(acc)
    }

    /// The velocity alone at a point off the polygons.
    pub fn velocity(&self, x: [f64; 2]) -> [f64; 2] {
        let mut acc = Field::default();
        for poly in &self.polygons {
            let n = poly.points.len();
            for s in 0..n {
                segment(poly, s, (s + 1) % n, x, Need::Velocity, &mut acc);
            }
        }
        self.scaled(acc).velocity
    }

    /// The accumulated integrals of `G f`, `r·f/r²` and `∂G f` times their constants.
    fn scaled(&self, acc: Field) -> Field {
        let cu = 1.0 / (4.0 * PI * self.viscosity);
        let mut out = acc;
        out.velocity = [acc.velocity[0] * cu, acc.velocity[1] * cu];
        out.pressure = acc.pressure / (2.0 * PI);
        for i in 0..2 {
            for j in 0..2 {
                out.gradient[i][j] = acc.gradient[i][j] * cu;
            }
        }
        out
    }
}

/// `∫_0^ℓ G(−s t) f(s) ds` for the segment from node `near` (the target) to `far`: `r = −s t`,
/// so `G = −ln s I + t t`, with `∫ ln s ds = ℓ ln ℓ − ℓ` and `∫ ln s (s/ℓ) ds = ℓ ln ℓ/2 − ℓ/4`.
fn endpoint_log(poly: &LoadedPolygon, near: usize, far: usize, acc: &mut Field) {
    let (xa, xb) = (poly.points[near], poly.points[far]);
    let (fa, fb) = (poly.density[near], poly.density[far]);
    let d = [xb[0] - xa[0], xb[1] - xa[1]];
    let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let t = [d[0] / l, d[1] / l];
    let log0 = l * l.ln() - l;
    let log1 = 0.5 * l * l.ln() - 0.25 * l;
    let mean = [0.5 * l * (fa[0] + fb[0]), 0.5 * l * (fa[1] + fb[1])];
    let tf = t[0] * mean[0] + t[1] * mean[1];
    for i in 0..2 {
        let log_part = fa[i] * log0 + (fb[i] - fa[i]) * log1;
        acc.velocity[i] += -log_part + t[i] * tf;
    }
}

/// The Gauss rule of the segment `a → b` for the target `x`, on pieces no longer than their
/// distance to `x`.
fn segment(poly: &LoadedPolygon, a: usize, b: usize, x: [f64; 2], need: Need, acc: &mut Field) {
    piece(poly, a, b, 0.0, 1.0, x, need, acc, 0);
}

#[allow(clippy::too_many_arguments)]
fn piece(
    poly: &LoadedPolygon,
    a: usize,
    b: usize,
    t0: f64,
    t1: f64,
    x: [f64; 2],
    need: Need,
    acc: &mut Field,
    depth: usize,
) {
    let (xa, xb) = (poly.points[a], poly.points[b]);
    let at = |t: f64| [xa[0] + t * (xb[0] - xa[0]), xa[1] + t * (xb[1] - xa[1])];
    let (p0, p1) = (at(t0), at(t1));
    let len = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
    let dist = point_segment_distance(x, p0, p1);
    if dist < len {
        assert!(
            depth < MAX_DEPTH && dist > 0.0,
            "single layer: the target ({:e}, {:e}) lies on a membrane segment",
            x[0],
            x[1]
        );
        let tm = 0.5 * (t0 + t1);
        piece(poly, a, b, t0, tm, x, need, acc, depth + 1);
        piece(poly, a, b, tm, t1, x, need, acc, depth + 1);
        return;
    }
    let (fa, fb) = (poly.density[a], poly.density[b]);
    for &(s, w) in &GAUSS_10 {
        let t = t0 + s * (t1 - t0);
        let y = at(t);
        let f = [fa[0] + t * (fb[0] - fa[0]), fa[1] + t * (fb[1] - fa[1])];
        let wl = w * len;
        let r = [x[0] - y[0], x[1] - y[1]];
        let r2 = r[0] * r[0] + r[1] * r[1];
        let rf = r[0] * f[0] + r[1] * f[1];
        let ln_r = 0.5 * r2.ln();
        for i in 0..2 {
            acc.velocity[i] += wl * (-ln_r * f[i] + r[i] * rf / r2);
        }
        if need == Need::All {
            acc.pressure += wl * rf / r2;
            // ∂(G_ij f_j)/∂r_k = −f_i r_k/r² + (r_i f_k + δ_ik r·f)/r² − 2 r_i (r·f) r_k/r⁴.
            for i in 0..2 {
                for k in 0..2 {
                    let delta = if i == k { rf } else { 0.0 };
                    acc.gradient[i][k] += wl
                        * ((-f[i] * r[k] + r[i] * f[k] + delta) / r2
                            - 2.0 * r[i] * rf * r[k] / (r2 * r2));
                }
            }
        }
    }
}

fn point_segment_distance(x: [f64; 2], p0: [f64; 2], p1: [f64; 2]) -> f64 {
    let d = [p1[0] - p0[0], p1[1] - p0[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = (((x[0] - p0[0]) * d[0] + (x[1] - p0[1]) * d[1]) / l2).clamp(0.0, 1.0);
    let q = [p0[0] + t * d[0] - x[0], p0[1] + t * d[1] - x[1]];
    (q[0] * q[0] + q[1] * q[1]).sqrt()
}

#[cfg(test)]
mod tests;
