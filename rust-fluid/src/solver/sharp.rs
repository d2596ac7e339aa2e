//! The sharp-interface reference: quasi-steady Stokes flow in the channel with the membrane's
//! load held **exactly** on the membrane, by singularity subtraction. It is the independent
//! reference of the immersed boundary's accuracy (docs/STUDIES.md §3, "A sharp reference"),
//! run by `capsule run --fluid sharp` on cases with `fluid.inertia = "none"`.
//!
//! **The split.** With the membrane's line load `f` (Eq. 18's nodal forces over their arc
//! shares), the Stokes problem `−μΔu + ∇p = f δ_Γ`, `∇·u = 0` with Eqs. 12–14 is written
//! `u = u_S + w`:
//! - `u_S` is the free-space single layer of `f` ([`crate::single_layer`]): it carries the
//!   whole singular behaviour (the pressure jump `[p] = f_n` and the velocity kink
//!   `μ[∂u/∂n] = −f_τ τ`) in closed form;
//! - `w` solves Stokes **without** any load, with the boundary data that make the sum satisfy
//!   the channel's conditions: `w = g − u_S` on the inlet and walls (`g` the Eq. 12 profile,
//!   zero on the walls), `w_y = 0` on the symmetry plane (where `u_S,y = 0` already, the
//!   polygon being mirrored), and the outlet traction `μ∂w/∂n − q n = −(μ∂u_S/∂n − p_S n)` (the
//!   natural condition of the gradient form; `2μD(·)n − p n` for the symmetric form), so that
//!   the sum is traction-free at the outlet (Eq. 13).
//!
//! `w` is smooth, so the Q2–P1disc solve converges at its full order, and it is sampled at the
//! membrane nodes through the Q2 basis (its own finite-element function, third order). Not
//! through the stream function: that spline assumes the channel's own wall data (no slip:
//! zero slope at the wall; and, in the full channel, `ψ = 0` along the lower wall), which `w`
//! does not have (`w = −u_S` there); sampled that way, a capsule on the axis of the full
//! channel drifted off it by 2e-7 m in 5 steps. The membrane velocity is `U_k = w(X_k) + u_S(X_k)`
//! and the inlet pressure `p_in = ⟨q⟩_in + ⟨p_S⟩_in`.
//!
//! **What it is not.** It has no inertia (a quasi-steady Stokes fluid: no state, `dt` unused),
//! and its cost grows with the membrane points times the boundary nodes. It shares the
//! membrane (Eqs. 4–10, 18) and the time stepping with the immersed boundary, but nothing of
//! its transfer (spreading and sampling of the load), which is what it judges.

use super::{apply_constraints, ChannelFlow};
use crate::assembly::{Convection, OperatorSpec};
use crate::boundary::boundary_nodes;
use crate::points::PointSet;
use crate::single_layer::SingleLayer;
use crate::FluidError;
use capsule_case::case::ViscousForm;
use capsule_case::channel::Domain;
use capsule_case::mesh::FacetMarker;

/// Gauss panels over the inlet for `⟨p_S⟩_in`.
const INLET_PANELS: usize = 32;

/// One sharp solve.
#[derive(Clone, Debug)]
pub struct SharpSolution {
    /// The membrane velocities `U_k` (m/s) at the requested nodes.
    pub velocities: Vec<[f64; 2]>,
    /// `p_in − p_out` (Pa): the mean of the total pressure over the inlet.
    pub inlet_pressure: f64,
    /// The smooth correction `w` (full scaled vector of the FE unknowns).
    pub correction: Vec<f64>,
}

impl ChannelFlow {
    /// Solve the sharp problem of the load `layer` and return the velocities at the polygon
    /// nodes `nodes` (`(polygon, node)` pairs of `layer`).
    pub fn solve_sharp(
        &mut self,
        layer: &SingleLayer,
        nodes: &[(usize, usize)],
    ) -> Result<SharpSolution, FluidError> {
        let k = self.symmetric_operator(0.0)?;
        let constraints = self.sharp_constraints(layer);
        let spec = OperatorSpec {
            mass: 0.0,
            viscous: self.settings.viscous_form,
            convection: Convection::None,
        };
        let lift = self.assembler.lift(&spec, &constraints);
        let mut b = self.outlet_load(layer);
        apply_constraints(&constraints, &lift, &mut b);
        let w = self.cache[k].1.solve(&b)?;

        let points: Vec<[f64; 2]> = nodes
            .iter()
            .map(|&(p, n)| layer.polygons()[p].points[n])
            .collect();
        let set = PointSet::locate(&self.mesh, self.dofs(), &points)?;
        let smooth = set.sample(self.dofs(), &w);
        let velocities = nodes
            .iter()
            .zip(&smooth)
            .map(|(&(p, n), s)| {
                let u = layer.velocity_at_node(p, n);
                [s[0] + u[0], s[1] + u[1]]
            })
            .collect();
        let inlet_pressure = self.inlet_pressure_of(&w) + self.inlet_mean_pressure(layer);
        Ok(SharpSolution {
            velocities,
            inlet_pressure,
            correction: w,
        })
    }

    /// The channel's Dirichlet values minus the single layer's velocity at each constrained
    /// node. On the symmetry plane of the half channel only `v` is fixed and `u_S,y = 0`
    /// there by the mirror symmetry, so nothing is evaluated (the membrane's axis nodes lie on
    /// that plane).
    fn sharp_constraints(&self, layer: &SingleLayer) -> crate::assembly::Constraints {
        let mut c = self.constraints.clone();
        let dofs = self.dofs();
        let symmetry: std::collections::HashSet<usize> = if dofs.domain == Domain::Half {
            boundary_nodes(dofs, FacetMarker::Symmetry)
                .into_iter()
                .collect()
        } else {
            Default::default()
        };
        for n in 0..dofs.velocity_nodes {
            let (dx, dy) = (dofs.velocity_dof(n, 0), dofs.velocity_dof(n, 1));
            if !c.fixed[dx] && !c.fixed[dy] {
                continue;
            }
            if !c.fixed[dx] && symmetry.contains(&n) {
                continue;
            }
            let u = layer.velocity(self.positions[n]);
            if c.fixed[dx] {
                c.values[dx] -= u[0];
            }
            if c.fixed[dy] {
                c.values[dy] -= u[1];
            }
        }
        c
    }

    /// The scaled load of the outlet traction `−(traction of u_S)` on `w`.
    fn outlet_load(&self, layer: &SingleLayer) -> Vec<f64> {
        let (s, mu) = (self.scale, self.settings.viscosity);
        let symmetric = self.settings.viscous_form == ViscousForm::Symmetric;
        let g = |x: f64, y: f64| {
            let f = layer.field([x * s, y * s]);
            let du = f.gradient;
            let mut t = [0.0; 2];
            for i in 0..2 {
                let sym = if symmetric { du[0][i] } else { 0.0 };
                t[i] = -(mu * (du[i][0] + sym) - if i == 0 { f.pressure } else { 0.0 });
            }
            t
        };
        let mut b = self.assembler.outlet_traction_vector(&g);
        let k = s / mu;
        b.iter_mut().for_each(|v| *v *= k);
        b
    }

    /// `(1/h) ∫_inlet p_S dy` (Pa) over the inlet's height `h`.
    fn inlet_mean_pressure(&self, layer: &SingleLayer) -> f64 {
        let h = self.mesh.inlet_height();
        let y0 = if self.dofs().domain == Domain::Half {
            0.0
        } else {
            -self.mesh.channel.hs
        };
        let panel = h / INLET_PANELS as f64;
        let mut sum = 0.0;
        for j in 0..INLET_PANELS {
            for (&t, &w) in crate::quadrature::GAUSS_POINTS
                .iter()
                .zip(&crate::quadrature::GAUSS_WEIGHTS)
            {
                let y = y0 + panel * (j as f64 + t);
                sum += w * panel * layer.field([0.0, y]).pressure;
            }
        }
        sum / h
    }
}
