//! L2 errors of a discrete solution against exact fields (verification), with the 4×4
//! Gauss rule of the assembly on the mapped cells. Results in SI:
//! `‖u_h − u‖ = (∫|u_h − u|² dx)^{1/2}` (m²/s) and `‖p_h − p‖` (Pa·m).

use crate::assembly::local::{cell_velocity, velocity_at, CellData, ReferenceTables};
use crate::solver::ChannelFlow;

impl ChannelFlow {
    /// `‖u_h − u‖_{L2}` of the full scaled solution `x` against `exact(x, y)` (m → m/s).
    pub fn velocity_l2_error(&self, x: &[f64], exact: &dyn Fn(f64, f64) -> [f64; 2]) -> f64 {
        let t = ReferenceTables::new();
        let a = &self.assembler;
        let s = self.scale;
        let mut e2 = 0.0;
        for c in 0..a.cells() {
            let nodes = a.dofs.cell_velocity_nodes(c);
            let data = CellData::new(&t, &a.geometry, &a.dofs, c);
            let (wx, wy) = cell_velocity(&a.dofs, x, &nodes);
            for q in &data.points {
                let (uh, _) = velocity_at(q, &wx, &wy);
                let ue = exact(q.x[0] * s, q.x[1] * s);
                e2 += q.w * ((uh[0] - ue[0]).powi(2) + (uh[1] - ue[1]).powi(2));
            }
        }
        (e2 * s * s).sqrt()
    }

    /// `‖p_h − p‖_{L2}` of the full scaled solution `x` against `exact(x, y)` (m → Pa).
    pub fn pressure_l2_error(&self, x: &[f64], exact: &dyn Fn(f64, f64) -> f64) -> f64 {
        let t = ReferenceTables::new();
        let a = &self.assembler;
        let s = self.scale;
        let pscale = self.settings.viscosity / s;
        let mut e2 = 0.0;
        for c in 0..a.cells() {
            let (p, np) = a.dofs.cell_pressure(c);
            let data = CellData::new(&t, &a.geometry, &a.dofs, c);
            for q in &data.points {
                let ph: f64 = (0..np)
                    .map(|k| q.psi[k] * x[a.dofs.pressure_dof(p[k])])
                    .sum::<f64>()
                    * pscale;
                e2 += q.w * (ph - exact(q.x[0] * s, q.x[1] * s)).powi(2);
            }
        }
        (e2 * s * s).sqrt()
    }
}
