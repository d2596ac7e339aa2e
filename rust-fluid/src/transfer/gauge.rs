//! The physical pressure under the adjoint stream-function spreading.
//!
//! The stream-function sampling `S` sees a velocity only through the fluxes of `u_x` through
//! the vertical cell edges; its transpose spreads a force onto those unknowns only. For a
//! divergence-free test velocity `v` the two spreadings agree to the sampling's interpolation
//! error, `Sᵀ F · v ≈ Wᵀ F · v` (W the velocity basis at the points, Eq. 18); they differ on
//! the test velocities that are not divergence-free, and there only the pressure answers. With
//! `b = Sᵀ F` the velocity is the one of the stream-function coupling and the pressure `p_S`
//! is that of the load `Sᵀ F`: the membrane's normal load (the Laplace jump) is missing from
//! it under the capsule. The pressure of the Eq. 18 point forces with the same velocity is
//! `p = p_S + g` with
//!
//! ```text
//! Bᵀ g ≈ d = (Wᵀ − Sᵀ) F     (least squares in the dual norm of a load:  B M⁻¹ Bᵀ g = B M⁻¹ d),
//! ```
//!
//! with `M` the lumped velocity mass matrix.
//!
//! The coupling needs `g` of a trial only through the inlet pressure, a linear functional
//! `ℓ_pᵀ g` of it: `ℓ_pᵀ N⁻¹ (C d) = (Cᵀ N⁻¹ ℓ_p)ᵀ d = yᵀ d` (N symmetric, `C d` the right-hand
//! side of the normal equations), so `y` is solved for once per mesh and a trial's share of the
//! inlet pressure is a dot product; the field `g` itself is solved for once a step, when the
//! step is committed (as the FEniCSx fluid does, `fenicsx_fluid.transfer.PressureGauge`).
//!
//! `Bᵀ` the pressure columns of the constrained operator (rows of the Dirichlet velocity
//! unknowns are zero there). `d` is, up to the small divergence-free part, the gradient of a
//! pressure field, and `g` is that field; the normal matrix `B Bᵀ` (pressure × pressure,
//! symmetric positive definite by the inf-sup condition) is factorised once per mesh.

use crate::linear::{Factorised, Symbolic};
use crate::space::DofMap;
use crate::sparse::{pattern_from_lists, CscMatrix};
use crate::FluidError;

/// `B` and the factorised `B Bᵀ` of one mesh and discretisation.
pub struct PressureGauge {
    pressure_unknowns: usize,
    /// By velocity unknown `i`: `(k, weights[i]·Bᵀ[i, k])` for the pressure unknowns `k`, so
    /// that the right-hand side of a load `d` that is nonzero near the membrane only is
    /// gathered from its nonzeros.
    by_row: Vec<Vec<(usize, f64)>>,
    normal: Factorised,
    /// Index of the first pressure unknown in the full vector.
    offset: usize,
    /// `y = Cᵀ N⁻¹ ℓ_p` over the velocity unknowns (module doc): `yᵀ d` is the inlet
    /// functional of the correction of `d`.
    inlet: Vec<f64>,
}

impl std::fmt::Debug for PressureGauge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PressureGauge")
            .field("pressure_unknowns", &self.pressure_unknowns)
            .finish()
    }
}

impl PressureGauge {
    /// From a constrained operator of the solver (any mass coefficient: the pressure block
    /// does not depend on it).
    /// `weights[i]`: the weight of velocity unknown `i` in the least squares (the inverse
    /// lumped mass: the dual norm of a load).
    /// `inlet`: the inlet functional's weights of the pressure unknowns (full-vector dof,
    /// weight), `Assembler::inlet_pressure_weights`.
    pub fn new(
        operator: &CscMatrix,
        dofs: &DofMap,
        weights: &[f64],
        inlet: &[(usize, f64)],
    ) -> Result<Self, FluidError> {
        let offset = dofs.pressure_dof(0);
        let np = dofs.pressure_dofs;
        let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); np];
        // Bᵀ[i, k] for velocity rows i < offset of the pressure columns k.
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); offset];
        for (k, column) in columns.iter_mut().enumerate() {
            let c = offset + k;
            for e in operator.col_ptr[c]..operator.col_ptr[c + 1] {
                let i = operator.row_idx[e];
                let v = operator.values[e];
                if i < offset && v != 0.0 {
                    column.push((i, v * weights[i]));
                    rows[i].push((k, v));
                }
            }
        }
        // N = B Bᵀ: N[k, l] = Σ_i Bᵀ[i, k] Bᵀ[i, l].
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); np];
        for row in &rows {
            for &(k, _) in row {
                lists[k].extend(row.iter().map(|&(l, _)| l));
            }
        }
        let mut normal = pattern_from_lists(lists);
        for (i, row) in rows.iter().enumerate() {
            for &(k, a) in row {
                for &(l, b) in row {
                    normal.add(l, k, weights[i] * a * b);
                }
            }
        }
        let symbolic = Symbolic::ldlt(&normal, None)?;
        let normal = Factorised::new(normal, &symbolic, &vec![1; np])?;
        let mut l = vec![0.0; np];
        for &(dof, w) in inlet {
            l[dof - offset] += w;
        }
        let z = normal.solve(&l)?;
        let mut y = vec![0.0; offset];
        for (column, zk) in columns.iter().zip(&z) {
            for &(i, v) in column {
                y[i] += v * zk;
            }
        }
        let mut by_row: Vec<Vec<(usize, f64)>> = vec![Vec::new(); offset];
        for (k, column) in columns.iter().enumerate() {
            for &(i, v) in column {
                by_row[i].push((k, v));
            }
        }
        Ok(PressureGauge {
            pressure_unknowns: np,
            by_row,
            normal,
            offset,
            inlet: y,
        })
    }

    /// The inlet functional `ℓ_pᵀ g` of the correction `g` of the load difference `d`,
    /// without solving for `g` (module doc).
    pub fn inlet_functional(&self, d: &[f64]) -> f64 {
        self.inlet.iter().zip(d).map(|(y, di)| y * di).sum()
    }

    /// `g` (pressure unknowns) of the load difference `d` (a full-size vector; its pressure
    /// part is ignored).
    pub fn correction(&self, d: &[f64]) -> Result<Vec<f64>, FluidError> {
        let mut rhs = vec![0.0; self.pressure_unknowns];
        for (row, &di) in self.by_row.iter().zip(d) {
            if di != 0.0 {
                for &(k, v) in row {
                    rhs[k] += v * di;
                }
            }
        }
        self.normal.solve(&rhs)
    }

    /// Add `g` to the pressure part of the full vector `u`.
    pub fn apply(&self, g: &[f64], u: &mut [f64]) {
        for (k, gk) in g.iter().enumerate() {
            u[self.offset + k] += gk;
        }
    }
}
