//! Cell-level integrals: the basis functions at the 4×4 Gauss points of a cell, mapped to the
//! physical (scaled) cell, and the local operator matrix of [`super::OperatorSpec`].
//!
//! Local DOF order: 9 `u_x` (Q2 local index `a = 3a_y + a_x`), 9 `u_y`, then the pressure
//! DOFs (4 for Q1, 3 for P1disc). For test `v = N_a e_c` and trial `u = N_b e_d`:
//! - mass `m (N_a, N_b) δ_cd`;
//! - gradient form `(∇N_a, ∇N_b) δ_cd`; symmetric form adds `(∂_d N_a, ∂_c N_b)`
//!   (from `2D(u):D(v) = ∇u:∇v + ∇uᵀ:∇v`);
//! - pressure `−(ψ_k, ∂_c N_a)` in the momentum row, the same entry transposed in the
//!   continuity row (`−(q, ∇·u)`);
//! - Oseen `c (N_a, w·∇N_b) δ_cd`; Newton adds `c (N_a, N_b ∂_d w_c)`.

use super::{Convection, OperatorSpec};
use crate::quadrature::cell_rule;
use crate::space::{basis, physical_gradient, DofMap, Geometry};
use capsule_case::case::ViscousForm;

/// Q2 values and reference gradients at the 16 Gauss points of the reference cell.
#[derive(Clone, Debug)]
pub struct ReferenceTables {
    pub xi: [f64; 16],
    pub eta: [f64; 16],
    pub weight: [f64; 16],
    pub n: [[f64; 9]; 16],
    pub dn: [[[f64; 2]; 9]; 16],
}

impl ReferenceTables {
    pub fn new() -> Self {
        let rule = cell_rule();
        let mut t = ReferenceTables {
            xi: [0.0; 16],
            eta: [0.0; 16],
            weight: [0.0; 16],
            n: [[0.0; 9]; 16],
            dn: [[[0.0; 2]; 9]; 16],
        };
        for (q, p) in rule.iter().enumerate() {
            t.xi[q] = p.xi;
            t.eta[q] = p.eta;
            t.weight[q] = p.weight;
            let (n, dn) = basis::q2(p.xi, p.eta);
            t.n[q] = n;
            t.dn[q] = dn;
        }
        t
    }
}

impl Default for ReferenceTables {
    fn default() -> Self {
        Self::new()
    }
}

/// The basis at one Gauss point of a physical cell.
#[derive(Clone, Copy, Debug)]
pub struct PointData {
    /// `w_q · det J`.
    pub w: f64,
    /// Scaled position.
    pub x: [f64; 2],
    pub n: [f64; 9],
    /// Physical (scaled) gradients.
    pub g: [[f64; 2]; 9],
    /// Pressure basis (trailing entry unused for P1disc).
    pub psi: [f64; 4],
}

/// The 16 Gauss points of one cell.
pub struct CellData {
    pub points: [PointData; 16],
    pub pressure_dofs: usize,
}

impl CellData {
    pub fn new(t: &ReferenceTables, geometry: &Geometry, dofs: &DofMap, c: usize) -> Self {
        let mut points = [PointData {
            w: 0.0,
            x: [0.0; 2],
            n: [0.0; 9],
            g: [[0.0; 2]; 9],
            psi: [0.0; 4],
        }; 16];
        for q in 0..16 {
            let m = geometry.eval(c, t.xi[q], t.eta[q]);
            let p = &mut points[q];
            p.w = t.weight[q] * m.det;
            p.x = m.x;
            p.n = t.n[q];
            for a in 0..9 {
                p.g[a] = physical_gradient(&m.inv_t, t.dn[q][a]);
            }
            p.psi = dofs.pressure_basis(t.xi[q], t.eta[q]);
        }
        CellData {
            points,
            pressure_dofs: dofs.pressure.local_dofs(),
        }
    }
}

/// The nodal values of `w` on the cell's 9 nodes, per component.
#[inline]
pub fn cell_velocity(dofs: &DofMap, w: &[f64], nodes: &[usize; 9]) -> ([f64; 9], [f64; 9]) {
    let mut wx = [0.0; 9];
    let mut wy = [0.0; 9];
    for a in 0..9 {
        wx[a] = w[dofs.velocity_dof(nodes[a], 0)];
        wy[a] = w[dofs.velocity_dof(nodes[a], 1)];
    }
    (wx, wy)
}

/// `w` and `∇w` (`gw[c][d] = ∂_d w_c`) at a Gauss point.
#[inline]
pub fn velocity_at(q: &PointData, wx: &[f64; 9], wy: &[f64; 9]) -> ([f64; 2], [[f64; 2]; 2]) {
    let mut w = [0.0; 2];
    let mut gw = [[0.0; 2]; 2];
    for a in 0..9 {
        w[0] += q.n[a] * wx[a];
        w[1] += q.n[a] * wy[a];
        for d in 0..2 {
            gw[0][d] += q.g[a][d] * wx[a];
            gw[1][d] += q.g[a][d] * wy[a];
        }
    }
    (w, gw)
}

/// The local matrix of `spec` on a cell (see the module docs for the entries).
/// `w_cell` are the nodal values `(w_x, w_y)` of the convecting velocity on the cell (ignored
/// without convection).
pub fn operator_matrix(
    data: &CellData,
    spec: &OperatorSpec,
    w_cell: &([f64; 9], [f64; 9]),
    local: &mut [[f64; 22]; 22],
) {
    for row in local.iter_mut() {
        row.iter_mut().for_each(|v| *v = 0.0);
    }
    let np = data.pressure_dofs;
    let conv = match spec.convection {
        Convection::None => None,
        Convection::Oseen { coefficient, .. } => Some((coefficient, false)),
        Convection::Newton { coefficient, .. } => Some((coefficient, true)),
    };
    let (wx, wy) = w_cell;
    for q in &data.points {
        let (wq, gw) = if conv.is_some() {
            velocity_at(q, wx, wy)
        } else {
            ([0.0; 2], [[0.0; 2]; 2])
        };
        for a in 0..9 {
            for b in 0..9 {
                let gg = q.g[a][0] * q.g[b][0] + q.g[a][1] * q.g[b][1];
                let mut diag = spec.mass * q.n[a] * q.n[b] + gg;
                if let Some((c, _)) = conv {
                    diag += c * q.n[a] * (wq[0] * q.g[b][0] + wq[1] * q.g[b][1]);
                }
                for cc in 0..2 {
                    local[9 * cc + a][9 * cc + b] += q.w * diag;
                }
                if spec.viscous == ViscousForm::Symmetric {
                    for cc in 0..2 {
                        for d in 0..2 {
                            local[9 * cc + a][9 * d + b] += q.w * q.g[a][d] * q.g[b][cc];
                        }
                    }
                }
                if let Some((c, true)) = conv {
                    for cc in 0..2 {
                        for d in 0..2 {
                            local[9 * cc + a][9 * d + b] += q.w * c * q.n[a] * q.n[b] * gw[cc][d];
                        }
                    }
                }
            }
            for k in 0..np {
                for cc in 0..2 {
                    let v = -q.w * q.psi[k] * q.g[a][cc];
                    local[9 * cc + a][18 + k] += v;
                    local[18 + k][9 * cc + a] += v;
                }
            }
        }
    }
}
