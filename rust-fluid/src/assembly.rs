//! Assembly of the discrete unsteady Stokes / Navier–Stokes system (Eqs. 2, 3 with the
//! boundary conditions 12–14) on the mapped quad mesh.
//!
//! # Weak form
//! Multiply the momentum equation (Eq. 2) `ρ(∂u/∂t + u·∇u) = −∇p + μ∇²u + f` by a test
//! velocity `v` vanishing on the Dirichlet boundary and integrate by parts:
//!
//! `ρ(∂u/∂t, v) + ρ(u·∇u, v) + μ(∇u, ∇v) − (p, ∇·v) = (f, v) + ∫_Γout (μ ∂u/∂n − p n)·v ds`.
//!
//! The outlet condition Eq. 13 (`n·∇u = 0`, `p = 0`) makes the boundary term vanish, so it is
//! natural for this *gradient form*; on the symmetry plane (Eq. 14, `v = 0`, `∂u/∂y = 0`) the
//! test function has `v_y = 0` and the remaining term `μ ∂u_x/∂y` is zero, natural too. The
//! *symmetric form* replaces `μ(∇u, ∇v)` by `2μ(D(u), D(v))`, whose natural outlet condition
//! is zero traction instead (docs/PHYSICS.md §4). Continuity (Eq. 3) is tested with `q`: `−(q, ∇·u) = 0`,
//! which makes the system symmetric. The membrane forces enter as point sources (Eqs. 16–18):
//! `(f, v) = Σ_j F_j·v(X_j)`.
//!
//! Time: BDF1 `ρ/Δt (u − uⁿ, v)`, BDF2 `ρ/(2Δt)(3u − 4uⁿ + uⁿ⁻¹, v)`. Convection: Newton
//! linearisation `ρ(w·∇δu + δu·∇w, v)` (steady problems), or Oseen `ρ(w·∇u, v)` with a known
//! advecting velocity `w` (the semi-implicit time steps).
//!
//! # Scaling
//! Lengths are scaled by `ℓ` (`x = ℓ x̂`), the momentum equation is divided by `μ` and the
//! pressure unknown is `p̃ = p ℓ/μ` (a velocity): with `dx = ℓ² dx̂`, `∇ = ∇̂/ℓ`,
//!
//! `(ρℓ²/(μΔt)) (u, v)̂ + (∇̂u, ∇̂v)̂ − (p̃, ∇̂·v)̂ + (ρℓ/μ)(w·∇̂u, v)̂ = (1/μ)[Σ F_j·v(X_j)
//! + ℓ²(f, v)̂ + ℓ ∫̂ g·v dŝ]`,
//!
//! so every block is of order one on the seed mesh. Quadrature: 4×4 Gauss points per cell.

pub mod local;

use crate::space::{DofMap, Geometry};
use crate::sparse::{pattern_from_lists, CscMatrix};
use capsule_case::case::ViscousForm;
use local::{CellData, ReferenceTables};

/// Dirichlet constraints: which DOFs are fixed and their values.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraints {
    pub fixed: Vec<bool>,
    pub values: Vec<f64>,
}

impl Constraints {
    pub fn free(n: usize) -> Self {
        Constraints {
            fixed: vec![false; n],
            values: vec![0.0; n],
        }
    }

    pub fn set(&mut self, dof: usize, value: f64) {
        self.fixed[dof] = true;
        self.values[dof] = value;
    }

    /// The constrained DOFs with their values.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.fixed
            .iter()
            .enumerate()
            .filter(|(_, &f)| f)
            .map(|(k, _)| (k, self.values[k]))
    }
}

/// The convection term of an operator.
#[derive(Clone, Copy, Debug)]
pub enum Convection<'a> {
    None,
    /// `c (w·∇u, v)`.
    Oseen {
        w: &'a [f64],
        coefficient: f64,
    },
    /// `c (w·∇u + u·∇w, v)`: the Jacobian of `c (u·∇u, v)` at `w`.
    Newton {
        w: &'a [f64],
        coefficient: f64,
    },
}

/// What goes into the matrix: `mass·M + viscous + divergence blocks + convection`.
#[derive(Clone, Copy, Debug)]
pub struct OperatorSpec<'a> {
    /// Coefficient of the velocity mass matrix (scaled: `ρℓ²/(μΔt)` times the BDF factor).
    pub mass: f64,
    pub viscous: ViscousForm,
    pub convection: Convection<'a>,
}

impl OperatorSpec<'_> {
    /// Whether the x and y velocity components are coupled: the symmetric form, or Newton's
    /// `u·∇w` term. The Oseen term `(w·∇u_c, v_c)` acts on each component separately.
    pub fn couples_components(&self) -> bool {
        self.viscous == ViscousForm::Symmetric
            || matches!(self.convection, Convection::Newton { .. })
    }

    /// Whether the operator is symmetric.
    pub fn is_symmetric(&self) -> bool {
        matches!(self.convection, Convection::None)
    }
}

/// The shared data of one discretised domain: numbering, geometry and the quadrature tables.
#[derive(Clone, Debug)]
pub struct Assembler {
    pub dofs: DofMap,
    pub geometry: Geometry,
    tables: ReferenceTables,
    /// [`Assembler::inlet_pressure_weights`], computed once.
    inlet_weights: Vec<(usize, f64)>,
}

/// A constrained operator: the matrix with Dirichlet rows/columns reduced to a unit diagonal
/// and the lift `A_{F,D} g_D` that moves to the right-hand side.
#[derive(Clone, Debug)]
pub struct ConstrainedOperator {
    pub matrix: CscMatrix,
    pub lift: Vec<f64>,
}

impl Assembler {
    pub fn new(dofs: DofMap, geometry: Geometry) -> Self {
        let inlet_weights = inlet_weights(&dofs, &geometry);
        Assembler {
            dofs,
            geometry,
            tables: ReferenceTables::new(),
            inlet_weights,
        }
    }

    pub fn cells(&self) -> usize {
        self.dofs.nx * self.dofs.ny
    }

    /// Global DOFs of cell `c`: 9 `u_x`, 9 `u_y`, then the pressure DOFs.
    fn cell_dofs(&self, c: usize) -> ([usize; 22], usize) {
        let nodes = self.dofs.cell_velocity_nodes(c);
        let (p, np) = self.dofs.cell_pressure(c);
        let mut out = [0; 22];
        for a in 0..9 {
            out[a] = self.dofs.velocity_dof(nodes[a], 0);
            out[9 + a] = self.dofs.velocity_dof(nodes[a], 1);
        }
        for k in 0..np {
            out[18 + k] = self.dofs.pressure_dof(p[k]);
        }
        (out, 18 + np)
    }

    /// The sparsity pattern of a constrained operator.
    pub fn pattern(&self, constraints: &Constraints, couple_components: bool) -> CscMatrix {
        let n = self.dofs.len();
        let mut cols: Vec<Vec<usize>> = (0..n).map(|k| vec![k]).collect();
        for c in 0..self.cells() {
            let (dofs, nloc) = self.cell_dofs(c);
            for (r_loc, &r) in dofs[..nloc].iter().enumerate() {
                if constraints.fixed[r] {
                    continue;
                }
                for (c_loc, &col) in dofs[..nloc].iter().enumerate() {
                    if constraints.fixed[col] || !block_coupled(r_loc, c_loc, couple_components) {
                        continue;
                    }
                    cols[col].push(r);
                }
            }
        }
        pattern_from_lists(cols)
    }

    /// Assemble the operator of `spec` into `pattern` (built by [`Assembler::pattern`] with
    /// the same constraints), eliminating the constraints symmetrically.
    pub fn assemble_operator(
        &self,
        spec: &OperatorSpec,
        constraints: &Constraints,
        pattern: &CscMatrix,
    ) -> ConstrainedOperator {
        let mut matrix = pattern.zeroed_like();
        let mut lift = vec![0.0; self.dofs.len()];
        let mut local = [[0.0; 22]; 22];
        for c in 0..self.cells() {
            let (dofs, nloc) = self.cell_dofs(c);
            let data = CellData::new(&self.tables, &self.geometry, &self.dofs, c);
            let w_cell = match spec.convection {
                Convection::None => ([0.0; 9], [0.0; 9]),
                Convection::Oseen { w, .. } | Convection::Newton { w, .. } => {
                    local::cell_velocity(&self.dofs, w, &self.dofs.cell_velocity_nodes(c))
                }
            };
            local::operator_matrix(&data, spec, &w_cell, &mut local);
            for r_loc in 0..nloc {
                let r = dofs[r_loc];
                if constraints.fixed[r] {
                    continue;
                }
                for c_loc in 0..nloc {
                    let v = local[r_loc][c_loc];
                    let col = dofs[c_loc];
                    if constraints.fixed[col] {
                        lift[r] += v * constraints.values[col];
                    } else if block_coupled(r_loc, c_loc, spec.couples_components()) {
                        matrix.add(r, col, v);
                    }
                }
            }
        }
        for (k, _) in constraints.iter() {
            matrix.add(k, k, 1.0);
        }
        ConstrainedOperator { matrix, lift }
    }

    /// The lift `A_{F,D} g_D` of `constraints`' values alone, for an operator already
    /// factorised with the same fixed DOFs (new Dirichlet values, same matrix).
    pub fn lift(&self, spec: &OperatorSpec, constraints: &Constraints) -> Vec<f64> {
        let mut lift = vec![0.0; self.dofs.len()];
        let mut local = [[0.0; 22]; 22];
        let still = ([0.0; 9], [0.0; 9]);
        for c in 0..self.cells() {
            let (dofs, nloc) = self.cell_dofs(c);
            if !dofs[..nloc].iter().any(|&d| constraints.fixed[d]) {
                continue;
            }
            let data = CellData::new(&self.tables, &self.geometry, &self.dofs, c);
            local::operator_matrix(&data, spec, &still, &mut local);
            for r_loc in 0..nloc {
                let r = dofs[r_loc];
                if constraints.fixed[r] {
                    continue;
                }
                for c_loc in 0..nloc {
                    let col = dofs[c_loc];
                    if constraints.fixed[col] {
                        lift[r] += local[r_loc][c_loc] * constraints.values[col];
                    }
                }
            }
        }
        lift
    }

    /// The scalar Q2 mass matrix `M_ab = (N_a, N_b)̂` over the velocity nodes (unconstrained).
    pub fn velocity_mass(&self) -> CscMatrix {
        let nv = self.dofs.velocity_nodes;
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); nv];
        for c in 0..self.cells() {
            let nodes = self.dofs.cell_velocity_nodes(c);
            for &a in &nodes {
                for &b in &nodes {
                    cols[b].push(a);
                }
            }
        }
        let mut m = pattern_from_lists(cols);
        for c in 0..self.cells() {
            let nodes = self.dofs.cell_velocity_nodes(c);
            let data = CellData::new(&self.tables, &self.geometry, &self.dofs, c);
            for q in &data.points {
                for a in 0..9 {
                    for b in 0..9 {
                        m.add(nodes[a], nodes[b], q.w * q.n[a] * q.n[b]);
                    }
                }
            }
        }
        m
    }

    /// `(f, v)̂` for a body force `f(x̂, ŷ)` given in the scaled coordinates.
    pub fn body_force_vector(&self, f: &dyn Fn(f64, f64) -> [f64; 2]) -> Vec<f64> {
        let mut b = vec![0.0; self.dofs.len()];
        for c in 0..self.cells() {
            let nodes = self.dofs.cell_velocity_nodes(c);
            let data = CellData::new(&self.tables, &self.geometry, &self.dofs, c);
            for q in &data.points {
                let fq = f(q.x[0], q.x[1]);
                for a in 0..9 {
                    for d in 0..2 {
                        b[self.dofs.velocity_dof(nodes[a], d)] += q.w * q.n[a] * fq[d];
                    }
                }
            }
        }
        b
    }

    /// `(f, v)̂` with a composite rule: cell `c` split into `n × n` equal sub-cells of its
    /// reference square, 2×2 Gauss points each, `n = subdivisions(c)`; cells with `n = 0` are
    /// skipped (where `f` is known to vanish). For a body force that jumps inside a cell (a
    /// load on one side of a membrane, docs/STUDIES.md §3, "Where the first order comes
    /// from"), where the cell's 4×4 Gauss rule errs at O(1) in that cell; the composite rule
    /// converges as the sub-cells shrink. Exact, like the 4×4 rule, for `f` affine in the
    /// reference coordinates of an affine cell.
    pub fn body_force_vector_composite(
        &self,
        f: &dyn Fn(f64, f64) -> [f64; 2],
        subdivisions: &dyn Fn(usize) -> usize,
    ) -> Vec<f64> {
        let gauss = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
        let mut b = vec![0.0; self.dofs.len()];
        for c in 0..self.cells() {
            let n = subdivisions(c);
            if n == 0 {
                continue;
            }
            let nodes = self.dofs.cell_velocity_nodes(c);
            let weight = 0.25 / (n * n) as f64;
            for (si, sj) in (0..n).flat_map(|si| (0..n).map(move |sj| (si, sj))) {
                for (gx, gy) in gauss
                    .iter()
                    .flat_map(|&gx| gauss.iter().map(move |&gy| (gx, gy)))
                {
                    let (xi, eta) = ((si as f64 + gx) / n as f64, (sj as f64 + gy) / n as f64);
                    let m = self.geometry.eval(c, xi, eta);
                    let fq = f(m.x[0], m.x[1]);
                    if fq == [0.0; 2] {
                        continue;
                    }
                    let (phi, _) = crate::space::basis::q2(xi, eta);
                    for a in 0..9 {
                        for d in 0..2 {
                            b[self.dofs.velocity_dof(nodes[a], d)] +=
                                weight * m.det * phi[a] * fq[d];
                        }
                    }
                }
            }
        }
        b
    }

    /// `∫̂_outlet g·v dŝ` for a traction `g(x̂, ŷ)` on the outlet facets (x = L, ξ = 1 of the
    /// last column), 4 Gauss points per facet.
    pub fn outlet_traction_vector(&self, g: &dyn Fn(f64, f64) -> [f64; 2]) -> Vec<f64> {
        let mut b = vec![0.0; self.dofs.len()];
        let nx = self.dofs.nx;
        for j in 0..self.dofs.ny {
            let c = j * nx + nx - 1;
            let nodes = self.dofs.cell_velocity_nodes(c);
            for (&eta, &w) in crate::quadrature::GAUSS_POINTS
                .iter()
                .zip(&crate::quadrature::GAUSS_WEIGHTS)
            {
                let p0 = self.geometry.map(c, 1.0, 0.0);
                let p1 = self.geometry.map(c, 1.0, 1.0);
                let ds = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
                let x = self.geometry.map(c, 1.0, eta);
                let gq = g(x[0], x[1]);
                let (n, _) = crate::space::basis::q2(1.0, eta);
                for a in 0..9 {
                    for d in 0..2 {
                        b[self.dofs.velocity_dof(nodes[a], d)] += w * ds * n[a] * gq[d];
                    }
                }
            }
        }
        b
    }

    /// The convection vector `(w·∇̂w, v)̂` of a velocity field `w` (full unknown vector).
    pub fn convection_vector(&self, w: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; self.dofs.len()];
        for c in 0..self.cells() {
            let nodes = self.dofs.cell_velocity_nodes(c);
            let data = CellData::new(&self.tables, &self.geometry, &self.dofs, c);
            let (wx, wy) = local::cell_velocity(&self.dofs, w, &nodes);
            for q in &data.points {
                let (wq, gw) = local::velocity_at(q, &wx, &wy);
                for d in 0..2 {
                    let conv = wq[0] * gw[d][0] + wq[1] * gw[d][1];
                    for a in 0..9 {
                        b[self.dofs.velocity_dof(nodes[a], d)] += q.w * q.n[a] * conv;
                    }
                }
            }
        }
        b
    }

    /// `∫̂ p̃ dŷ` over the inlet facets (x = 0, ξ = 0 of the first column), 4 Gauss points
    /// per facet; the pressure part of `x` only.
    pub fn inlet_pressure_integral(&self, x: &[f64]) -> f64 {
        self.inlet_weights.iter().map(|&(dof, w)| w * x[dof]).sum()
    }

    /// The inlet pressure integral `∫_inlet p dy` as weights of the pressure unknowns it
    /// touches (`(dof, weight)`, each dof once): Gauss quadrature on the inlet edges of the
    /// first column of cells.
    pub fn inlet_pressure_weights(&self) -> &[(usize, f64)] {
        &self.inlet_weights
    }
}

/// Which local blocks carry entries: u_x–u_x, u_y–u_y always; u_x–u_y only when coupled;
/// velocity–pressure both ways; no pressure–pressure block.
#[inline]
fn block_coupled(r_loc: usize, c_loc: usize, couple_components: bool) -> bool {
    let kind = |k: usize| {
        if k < 9 {
            0
        } else if k < 18 {
            1
        } else {
            2
        }
    };
    match (kind(r_loc), kind(c_loc)) {
        (2, 2) => false,
        (0, 1) | (1, 0) => couple_components,
        _ => true,
    }
}

/// The weights of [`Assembler::inlet_pressure_weights`].
fn inlet_weights(dofs: &DofMap, geometry: &Geometry) -> Vec<(usize, f64)> {
    let nx = dofs.nx;
    let mut out: Vec<(usize, f64)> = Vec::new();
    for j in 0..dofs.ny {
        let c = j * nx;
        let (p, np) = dofs.cell_pressure(c);
        let p0 = geometry.map(c, 0.0, 0.0);
        let p1 = geometry.map(c, 0.0, 1.0);
        let ds = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
        for (&eta, &w) in crate::quadrature::GAUSS_POINTS
            .iter()
            .zip(&crate::quadrature::GAUSS_WEIGHTS)
        {
            let psi = dofs.pressure_basis(0.0, eta);
            for k in 0..np {
                let dof = dofs.pressure_dof(p[k]);
                match out.iter_mut().find(|(d, _)| *d == dof) {
                    Some((_, v)) => *v += w * ds * psi[k],
                    None => out.push((dof, w * ds * psi[k])),
                }
            }
        }
    }
    out
}
