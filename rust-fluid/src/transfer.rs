//! The two transfer operators between the membrane nodes and the fluid, as the case chooses
//! them (`coupling.sampling`, `coupling.spreading`; docs/ARCHITECTURE.md, "Membrane velocity
//! and force spreading"):
//!
//! - **sampling** `U = S u`: the Q2 basis at the nodes ([`PointSet::sample`]), or the curl
//!   of the C¹ stream function of the discrete velocity ([`StreamFunction`]), whose input
//!   is the flux of `u_x` through every vertical cell edge. On a Q2 velocity the trace of
//!   `u_x` on a vertical (straight) edge is quadratic in y, so Simpson's rule on the edge's
//!   three nodes is exact: `flux = Δy (u₀ + 4u_m + u₁)/6`;
//! - **spreading** `b += Wᵀ F`: the Q2 basis ([`PointSet::spread`], Eq. 18), or the
//!   transpose of the sampling (`adjoint`): for the stream function, `Sᵀ F` on the fluxes,
//!   then the transpose of Simpson's rule onto the `u_x` unknowns of the edges' nodes. The
//!   pressure is then that of the load `Sᵀ F`; [`gauge`] adds back what the point forces'
//!   normal load puts into it, so that every pressure the solver reports is physical.

pub mod gauge;
pub mod kink_field;

use crate::points::PointSet;
use crate::space::DofMap;
use crate::stream::StreamFunction;
use capsule_case::case::{Sampling, Spreading, StreamSpline};
use capsule_case::mesh::QuadMesh;

/// The sampling and spreading of one solver.
#[derive(Clone, Debug)]
pub struct Transfer {
    pub sampling: Sampling,
    pub spreading: Spreading,
    stream: Option<StreamFunction>,
}

impl Transfer {
    pub fn new(
        mesh: &QuadMesh,
        sampling: Sampling,
        spline: StreamSpline,
        spreading: Spreading,
    ) -> Self {
        let stream = match (sampling, spline) {
            (Sampling::Basis, _) => None,
            (Sampling::StreamFunction, StreamSpline::Interpolating) => {
                Some(StreamFunction::new(mesh))
            }
            (Sampling::StreamFunction, StreamSpline::QuasiInterpolating) => {
                Some(StreamFunction::quasi_interpolating(mesh))
            }
        };
        Transfer {
            sampling,
            spreading,
            stream,
        }
    }

    /// Whether the spreading is the stream function's transpose, whose pressure needs the
    /// [`gauge`] correction.
    pub fn spreads_through_the_stream_function(&self) -> bool {
        self.stream.is_some() && self.spreading == Spreading::Adjoint
    }

    /// `d = scale·(Wᵀ − Sᵀ) F`: the load the basis spreading would add to this one's.
    pub fn spreading_difference(
        &self,
        dofs: &DofMap,
        set: &PointSet,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
        scale: f64,
    ) -> Vec<f64> {
        let mut d = vec![0.0; dofs.len()];
        set.spread(dofs, forces, scale, &mut d);
        if let Some(stream) = &self.stream {
            let loads = stream.spread(points, forces);
            add_flux_transpose(dofs, stream, &loads, -scale, &mut d);
        }
        d
    }

    /// The stream-function sampler, if the sampling uses one.
    pub fn stream(&self) -> Option<&StreamFunction> {
        self.stream.as_ref()
    }

    /// `b += scale · Wᵀ F` for the forces at the located points.
    pub fn spread(
        &self,
        dofs: &DofMap,
        set: &PointSet,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
        scale: f64,
        b: &mut [f64],
    ) {
        match (&self.stream, self.spreading) {
            (Some(stream), Spreading::Adjoint) => {
                let loads = stream.spread(points, forces);
                add_flux_transpose(dofs, stream, &loads, scale, b);
            }
            _ => set.spread(dofs, forces, scale, b),
        }
    }

    /// `U = S u` at the located points from a full unknown vector.
    pub fn sample(
        &self,
        dofs: &DofMap,
        set: &PointSet,
        points: &[[f64; 2]],
        u: &[f64],
    ) -> Vec<[f64; 2]> {
        match &self.stream {
            Some(stream) => stream.sample(&edge_fluxes(dofs, stream, u), points),
            None => set.sample(dofs, u),
        }
    }
}

/// The `u_x` unknowns of the three Q2 nodes of vertical edge `e = i·ny + k`, bottom first.
fn edge_dofs(dofs: &DofMap, e: usize) -> [usize; 3] {
    let (i, k) = (e / dofs.ny, e % dofs.ny);
    [0, 1, 2].map(|a| dofs.velocity_dof(dofs.lattice_node(2 * i, 2 * k + a), 0))
}

/// Simpson's weights `Δy·(1, 4, 1)/6` of an edge.
fn simpson(height: f64) -> [f64; 3] {
    [height / 6.0, 4.0 * height / 6.0, height / 6.0]
}

/// The flux of `u_x` through every vertical cell edge (exact for Q2).
pub fn edge_fluxes(dofs: &DofMap, stream: &StreamFunction, u: &[f64]) -> Vec<f64> {
    (0..stream.edges())
        .map(|e| {
            let w = simpson(stream.edge_height(e));
            edge_dofs(dofs, e)
                .iter()
                .zip(w)
                .map(|(&d, wk)| wk * u[d])
                .sum()
        })
        .collect()
}

/// `b += scale · (flux rule)ᵀ loads`.
fn add_flux_transpose(
    dofs: &DofMap,
    stream: &StreamFunction,
    loads: &[f64],
    scale: f64,
    b: &mut [f64],
) {
    for (e, &load) in loads.iter().enumerate() {
        let w = simpson(stream.edge_height(e));
        for (&d, wk) in edge_dofs(dofs, e).iter().zip(w) {
            b[d] += scale * wk * load;
        }
    }
}
