//! One capsule's membrane as the simulation holds it: a half ring on the symmetry plane of
//! the half channel ([`Membrane`], Eqs. 8–10, 15, 18: both end nodes on `y = 0`, their
//! `y` fixed), or a closed ring in the full channel ([`FullRing`]: every node free, Eq. 15 does
//! not apply). [`Ring`] gives both the same interface: forces, energy, advection (Eq. 11),
//! tensions and the whole capsule's geometry (area, perimeter, centroid, curvature, the
//! optional area correction).

use crate::geometry::{
    centroid, enclosed_area, max_curvature, perimeter, ring_area, ring_centroid,
    ring_max_curvature, ring_perimeter, try_correct_area, try_correct_ring_area,
};
use crate::{FullRing, Membrane, MembraneError};
use nalgebra::Vector2;

/// Which kind of ring: the half ring of the half channel (its lower half the mirror image), or
/// the closed ring of the full channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RingKind {
    Half,
    Closed,
}

/// A capsule's membrane (module doc).
#[derive(Clone, Debug, PartialEq)]
pub enum Ring {
    Half(Membrane),
    Closed(FullRing),
}

impl From<Membrane> for Ring {
    fn from(m: Membrane) -> Ring {
        Ring::Half(m)
    }
}

impl From<FullRing> for Ring {
    fn from(r: FullRing) -> Ring {
        Ring::Closed(r)
    }
}

impl Ring {
    /// The initial ring of a validated capsule: the half ring (`capsule.points` nodes) or the
    /// closed one (`2(points − 1)` nodes, [`FullRing::from_capsule`]).
    pub fn from_capsule(
        c: &capsule_case::case::Capsule,
        kind: RingKind,
    ) -> (Ring, Vec<Vector2<f64>>) {
        match kind {
            RingKind::Half => {
                let (m, x) = Membrane::from_capsule(c);
                (Ring::Half(m), x)
            }
            RingKind::Closed => {
                let (r, x) = FullRing::from_capsule(c);
                (Ring::Closed(r), x)
            }
        }
    }

    /// Segments of the ring of a capsule of `half_points` points: `N − 1` on the half ring,
    /// `2(N − 1)` on the closed one.
    pub fn segments_of(kind: RingKind, half_points: usize) -> usize {
        match kind {
            RingKind::Half => half_points - 1,
            RingKind::Closed => FullRing::points_of(half_points),
        }
    }

    pub fn kind(&self) -> RingKind {
        match self {
            Ring::Half(_) => RingKind::Half,
            Ring::Closed(_) => RingKind::Closed,
        }
    }

    /// Number of nodes.
    pub fn points(&self) -> usize {
        match self {
            Ring::Half(m) => m.points(),
            Ring::Closed(r) => r.points(),
        }
    }

    /// Unstressed segment lengths ℓ0 (m).
    pub fn rest_lengths(&self) -> &[f64] {
        match self {
            Ring::Half(m) => &m.rest_lengths,
            Ring::Closed(r) => &r.rest_lengths,
        }
    }

    /// The point forces on the fluid (Eq. 18), N/m.
    pub fn nodal_forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        match self {
            Ring::Half(m) => m.nodal_forces(x),
            Ring::Closed(r) => r.nodal_forces(x),
        }
    }

    /// Elastic + bending energy (J/m); the half ring's is half the mirrored capsule's.
    pub fn energy(&self, x: &[Vector2<f64>]) -> f64 {
        match self {
            Ring::Half(m) => m.energy(x),
            Ring::Closed(r) => r.energy(x),
        }
    }

    /// Eq. 11: `B + dt·U` (the half ring's end nodes kept on `y = 0`).
    pub fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        match self {
            Ring::Half(m) => m.advect(x_n, u, dt),
            Ring::Closed(r) => r.advect(x_n, u, dt),
        }
    }

    /// Segment tensions (Pa).
    pub fn tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        match self {
            Ring::Half(m) => m.tensions(x),
            Ring::Closed(r) => r.tensions(x),
        }
    }

    /// Nodal tensions (the mean of the node's segments), Pa.
    pub fn nodal_tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        match self {
            Ring::Half(m) => m.nodal_tensions(x),
            Ring::Closed(r) => r.nodal_tensions(x),
        }
    }

    /// Largest segment tension, Pa.
    pub fn max_tension(&self, x: &[Vector2<f64>]) -> f64 {
        self.tensions(x)
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Area of the whole capsule, m².
    pub fn area(&self, x: &[Vector2<f64>]) -> f64 {
        match self {
            Ring::Half(_) => enclosed_area(x),
            Ring::Closed(_) => ring_area(x),
        }
    }

    /// Perimeter of the whole capsule, m.
    pub fn perimeter(&self, x: &[Vector2<f64>]) -> f64 {
        match self {
            Ring::Half(_) => perimeter(x),
            Ring::Closed(_) => ring_perimeter(x),
        }
    }

    /// Area centroid of the whole capsule (`y = 0` for the half ring), m.
    pub fn centroid(&self, x: &[Vector2<f64>]) -> Vector2<f64> {
        match self {
            Ring::Half(_) => centroid(x),
            Ring::Closed(_) => ring_centroid(x),
        }
    }

    /// Largest absolute discrete curvature, 1/m.
    pub fn max_curvature(&self, x: &[Vector2<f64>]) -> f64 {
        match self {
            Ring::Half(_) => max_curvature(x),
            Ring::Closed(_) => ring_max_curvature(x),
        }
    }

    /// The area-conserving correction to the area `target` (m²).
    pub fn try_correct_area(
        &self,
        x: &[Vector2<f64>],
        target: f64,
    ) -> Result<Vec<Vector2<f64>>, MembraneError> {
        match self {
            Ring::Half(_) => try_correct_area(x, target),
            Ring::Closed(_) => try_correct_ring_area(x, target),
        }
    }
}
