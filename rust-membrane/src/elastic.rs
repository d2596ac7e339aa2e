//! The one kernel of the elastic segments (Eqs. 8–10, 18), shared by the half membrane (an
//! open polyline) and the full ring (a closed loop), so that the two can be compared.
//!
//! Segment `j` joins node `j` to node `j+1` (to node 0 for the last segment of a closed
//! loop). Its tension is the law's `T_j = T(λ_j)` of its stretch `λ_j = ℓ_j/ℓ0_j`
//! (`crate::law`; Hooke: `E/(1−ν²)(λ_j − 1)`) and it pulls its two end nodes
//! towards each other with the line force `h T_j t_j`: node `j` gets `+h T_j t_j`, node `j+1`
//! gets `−h T_j t_j`. Summed per node this is `F_k = h (T_k t_k − T_{k−1} t_{k−1})`, which is
//! `−∂W/∂X_k` of `W = Σ_j h ℓ0_j W(λ_j)` (Hooke: `W(λ) = ½ E/(1−ν²)(λ − 1)²`). Because every
//! segment adds an equal and opposite pair along its own direction, the forces of a closed
//! loop have zero sum and zero torque to rounding.

use super::law::TensionLaw;
use super::MembraneParams;
use nalgebra::{DMatrix, Matrix2, Vector2};

/// Connectivity of the nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Topology {
    /// `N` nodes, `N − 1` segments (the half membrane).
    Open,
    /// `N` nodes, `N` segments, the last joining node `N−1` to node 0 (the full ring).
    Closed,
}

impl Topology {
    pub(crate) fn segments(self, nodes: usize) -> usize {
        match self {
            Topology::Open => nodes.saturating_sub(1),
            Topology::Closed => nodes,
        }
    }
}

/// The vector `X_{j+1} − X_j` of segment `j`.
fn chord(x: &[Vector2<f64>], j: usize) -> Vector2<f64> {
    x[(j + 1) % x.len()] - x[j]
}

/// Segment lengths `ℓ_j`.
pub(crate) fn lengths(x: &[Vector2<f64>], topology: Topology) -> Vec<f64> {
    (0..topology.segments(x.len()))
        .map(|j| chord(x, j).norm())
        .collect()
}

/// Segment tensions `T_j = T(ℓ_j/ℓ0_j)` of the law (Pa).
pub(crate) fn tensions(
    x: &[Vector2<f64>],
    rest_lengths: &[f64],
    params: &MembraneParams,
    topology: Topology,
) -> Vec<f64> {
    debug_assert_eq!(rest_lengths.len(), topology.segments(x.len()));
    rest_lengths
        .iter()
        .enumerate()
        .map(|(j, &l0)| params.law.tension(chord(x, j).norm() / l0))
        .collect()
}

/// Nodal forces on the fluid `F_k = h (T_k t_k − T_{k−1} t_{k−1})` (N/m), with no end-node
/// treatment: an open polyline's end nodes get `h T_0 t_0` and `−h T_{N−2} t_{N−2}`.
pub(crate) fn forces(
    x: &[Vector2<f64>],
    rest_lengths: &[f64],
    params: &MembraneParams,
    topology: Topology,
) -> Vec<Vector2<f64>> {
    debug_assert_eq!(rest_lengths.len(), topology.segments(x.len()));
    let n = x.len();
    let mut f = vec![Vector2::zeros(); n];
    for (j, &l0) in rest_lengths.iter().enumerate() {
        let d = chord(x, j);
        let l = d.norm();
        let tension = params.law.tension(l / l0);
        // h T_j t_j, with t_j = d / ℓ_j.
        let pull = d * (params.thickness * tension / l);
        f[j] += pull;
        f[(j + 1) % n] -= pull;
    }
    f
}

/// Elastic energy `W = Σ_j h ℓ0_j W(ℓ_j/ℓ0_j)` (J/m); Hooke: `Σ_j ½ E/(1−ν²) h ℓ0_j (ℓ_j/ℓ0_j − 1)²`.
pub(crate) fn energy(
    x: &[Vector2<f64>],
    rest_lengths: &[f64],
    params: &MembraneParams,
    topology: Topology,
) -> f64 {
    debug_assert_eq!(rest_lengths.len(), topology.segments(x.len()));
    rest_lengths
        .iter()
        .enumerate()
        .map(|(j, &l0)| params.thickness * l0 * params.law.energy_density(chord(x, j).norm() / l0))
        .sum()
}

/// Jacobian `∂F/∂X` of [`forces`] (no end-node treatment), `2N × 2N`, row/column `2k + c`
/// for component `c` of node `k`. Segment `j`'s pull `p = h T(ℓ) d/ℓ` (`d = X_{j+1} − X_j`)
/// has `∂p/∂d = h [T′(λ)/ℓ0 · t tᵀ + (T/ℓ)(I − t tᵀ)]` (Hooke: `T′ = E/(1−ν²)`): the axial
/// stiffness along the segment and the geometric (tension) stiffness across it.
pub(crate) fn force_jacobian(
    x: &[Vector2<f64>],
    rest_lengths: &[f64],
    params: &MembraneParams,
    topology: Topology,
) -> DMatrix<f64> {
    debug_assert_eq!(rest_lengths.len(), topology.segments(x.len()));
    let n = x.len();
    let mut jac = DMatrix::zeros(2 * n, 2 * n);
    for (j, &l0) in rest_lengths.iter().enumerate() {
        let d = chord(x, j);
        let l = d.norm();
        let t = d / l;
        let tension = params.law.tension(l / l0);
        let ttt = t * t.transpose();
        let k: Matrix2<f64> = (ttt * (params.law.tension_slope(l / l0) / l0)
            + (Matrix2::identity() - ttt) * (tension / l))
            * params.thickness;
        let (a, b) = (j, (j + 1) % n);
        // F_a += p, F_b −= p; ∂p/∂X_b = k, ∂p/∂X_a = −k.
        for (row, col, sign) in [(a, a, -1.0), (a, b, 1.0), (b, a, 1.0), (b, b, -1.0)] {
            let mut block = jac.fixed_view_mut::<2, 2>(2 * row, 2 * col);
            block += k * sign;
        }
    }
    jac
}
