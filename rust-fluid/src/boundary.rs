//! Dirichlet data of the channel (Eqs. 12–14), found **topologically**: the constrained DOFs
//! are the Q2 lattice nodes of the boundary facets (including their mid-edge nodes), never
//! selected by a geometric predicate on `y = H(x)` (docs/PHYSICS.md §4: the mid-edge nodes lie on the
//! straight chords, not on the cosine).
//!
//! - inlet (x = 0, Eq. 12): `u = 3V̄/2 (1 − (y/Hs)²)`, `v = 0` at the Q2 nodes of the inlet,
//!   over `0 ≤ y ≤ Hs` (half channel) or `−Hs ≤ y ≤ Hs` (full channel: the same even
//!   profile, twice the half channel's flow rate `2V̄Hs`);
//! - wall (y = H(x), and y = −H(x) in the full channel): `u = v = 0`;
//! - symmetry (y = 0, Eq. 14; half channel only): `v = 0` (the tangential stress condition is
//!   natural);
//! - outlet (x = L, Eq. 13): natural.
//!
//! The wall value wins at the wall corners; the inlet value wins where the inlet meets the
//! symmetry plane (both give `v = 0` there).

use crate::assembly::Constraints;
use crate::space::DofMap;
use capsule_case::channel::Domain;
use capsule_case::mesh::FacetMarker;

/// The Q2 lattice nodes on the facets with `marker`: the bottom row is the symmetry plane of
/// the half channel and the lower wall of the full one (which has no symmetry facets).
pub fn boundary_nodes(dofs: &DofMap, marker: FacetMarker) -> Vec<usize> {
    let (mx, my) = (2 * dofs.nx, 2 * dofs.ny);
    let row = |j: usize| (0..=mx).map(move |i| dofs.lattice_node(i, j));
    let full = dofs.domain == Domain::Full;
    match marker {
        FacetMarker::Inlet => (0..=my).map(|j| dofs.lattice_node(0, j)).collect(),
        FacetMarker::Outlet => (0..=my).map(|j| dofs.lattice_node(mx, j)).collect(),
        FacetMarker::Symmetry if full => Vec::new(),
        FacetMarker::Symmetry => row(0).collect(),
        FacetMarker::Wall if full => row(0).chain(row(my)).collect(),
        FacetMarker::Wall => row(my).collect(),
    }
}

/// The parabolic inflow of Eq. 12: `u(y) = 3V̄/2 (1 − (y/Hs)²)`.
pub fn inlet_profile(mean_velocity: f64, hs: f64, y: f64) -> f64 {
    1.5 * mean_velocity * (1.0 - (y / hs).powi(2))
}

/// The constraints of Eqs. 12–14. `positions` are the Q2 node positions in metres.
pub fn channel_constraints(
    dofs: &DofMap,
    positions: &[[f64; 2]],
    mean_velocity: f64,
    hs: f64,
) -> Constraints {
    let mut c = Constraints::free(dofs.len());
    for n in boundary_nodes(dofs, FacetMarker::Symmetry) {
        c.set(dofs.velocity_dof(n, 1), 0.0);
    }
    for n in boundary_nodes(dofs, FacetMarker::Inlet) {
        c.set(
            dofs.velocity_dof(n, 0),
            inlet_profile(mean_velocity, hs, positions[n][1]),
        );
        c.set(dofs.velocity_dof(n, 1), 0.0);
    }
    for n in boundary_nodes(dofs, FacetMarker::Wall) {
        c.set(dofs.velocity_dof(n, 0), 0.0);
        c.set(dofs.velocity_dof(n, 1), 0.0);
    }
    c
}

/// Both velocity components fixed to `exact(x, y)` (metres → m/s) on the facets of
/// `markers` (verification with manufactured and exact solutions).
pub fn exact_constraints(
    dofs: &DofMap,
    positions: &[[f64; 2]],
    markers: &[FacetMarker],
    exact: &dyn Fn(f64, f64) -> [f64; 2],
) -> Constraints {
    let mut c = Constraints::free(dofs.len());
    for &m in markers {
        for n in boundary_nodes(dofs, m) {
            let u = exact(positions[n][0], positions[n][1]);
            c.set(dofs.velocity_dof(n, 0), u[0]);
            c.set(dofs.velocity_dof(n, 1), u[1]);
        }
    }
    c
}
