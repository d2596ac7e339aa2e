//! Finite element spaces on the structured mapped quad mesh (`capsule_case::mesh::QuadMesh`).
//!
//! - Velocity: Q2, continuous. Its nodes form a `(2nx+1) × (2ny+1)` lattice; lattice node
//!   `(I, J)` has the global index `J·(2nx+1) + I` and sits at the bilinear image of the
//!   reference point `(I/2 − i, J/2 − j)` of cell `(i, j)` (the mid-edge and centre nodes lie
//!   on the straight chords, docs/ARCHITECTURE.md "The mesh"). The unknown vector stores
//!   `[u_x of every node, u_y of every node, pressure]`.
//! - Pressure: Q1 continuous (Taylor–Hood; the mesh nodes, index `j·(nx+1) + i`) or P1disc
//!   (3 DOFs per cell, `3c + {0, 1, 2}` for `{1, ξ, η}`, reference-cell span as basix "DPC").
//!
//! The geometry map of cell `c` is bilinear,
//! `x(ξ, η) = Σ_k φ_k(ξ, η) x_k` over its corners in counter-clockwise order, and
//! physical gradients are `∇N = J⁻ᵀ ∇̂N` with `J = ∂x/∂(ξ, η)`.

pub mod basis;

use crate::FluidError;
use capsule_case::case::Discretisation;
use capsule_case::channel::Domain;
use capsule_case::mesh::QuadMesh;

/// Which pressure space accompanies the Q2 velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureSpace {
    /// Continuous Q1 (Taylor–Hood).
    Q1,
    /// Discontinuous span{1, ξ, η} on the reference cell (basix "DPC" degree 1).
    P1Disc,
}

impl PressureSpace {
    /// The pressure space of a case discretisation, or an error for the pairs that only the
    /// FEniCSx solver offers.
    pub fn from_discretisation(d: Discretisation) -> Result<Self, FluidError> {
        match d {
            Discretisation::Q2P1disc => Ok(Self::P1Disc),
            Discretisation::Q2Q1 => Ok(Self::Q1),
            other => Err(FluidError::Unsupported(format!("{other:?}"))),
        }
    }

    /// Local pressure DOFs per cell.
    pub fn local_dofs(self) -> usize {
        match self {
            Self::Q1 => 4,
            Self::P1Disc => 3,
        }
    }

    /// Short name as in the case file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Q1 => "q2-q1",
            Self::P1Disc => "q2-p1disc",
        }
    }
}

/// Global numbering of the mixed space and the local-to-global maps of each cell.
#[derive(Clone, Debug)]
pub struct DofMap {
    pub nx: usize,
    /// Rows of cells across the domain, `QuadMesh::rows`: the case's `ny` in the half
    /// channel, `2·ny` in the full one.
    pub ny: usize,
    /// The simulated domain: which lattice rows are walls or the symmetry plane.
    pub domain: Domain,
    pub pressure: PressureSpace,
    /// Number of Q2 nodes, `(2nx+1)(2ny+1)`.
    pub velocity_nodes: usize,
    /// Number of pressure DOFs.
    pub pressure_dofs: usize,
}

impl DofMap {
    pub fn new(mesh: &QuadMesh, pressure: PressureSpace) -> Self {
        let (nx, ny) = (mesh.nx, mesh.rows());
        let pressure_dofs = match pressure {
            PressureSpace::Q1 => (nx + 1) * (ny + 1),
            PressureSpace::P1Disc => 3 * nx * ny,
        };
        DofMap {
            nx,
            ny,
            domain: mesh.domain(),
            pressure,
            velocity_nodes: (2 * nx + 1) * (2 * ny + 1),
            pressure_dofs,
        }
    }

    /// Total number of unknowns `2·velocity_nodes + pressure_dofs`.
    pub fn len(&self) -> usize {
        2 * self.velocity_nodes + self.pressure_dofs
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Global index of lattice node `(I, J)`.
    #[inline]
    pub fn lattice_node(&self, big_i: usize, big_j: usize) -> usize {
        big_j * (2 * self.nx + 1) + big_i
    }

    /// DOF of component `d` (0: x, 1: y) of velocity node `node`.
    #[inline]
    pub fn velocity_dof(&self, node: usize, d: usize) -> usize {
        d * self.velocity_nodes + node
    }

    /// DOF of pressure unknown `k`.
    #[inline]
    pub fn pressure_dof(&self, k: usize) -> usize {
        2 * self.velocity_nodes + k
    }

    /// The 9 Q2 nodes of cell `c`, local index `a = 3·a_y + a_x`.
    #[inline]
    pub fn cell_velocity_nodes(&self, c: usize) -> [usize; 9] {
        let (i, j) = (c % self.nx, c / self.nx);
        let mut out = [0; 9];
        for ay in 0..3 {
            for ax in 0..3 {
                out[3 * ay + ax] = self.lattice_node(2 * i + ax, 2 * j + ay);
            }
        }
        out
    }

    /// The pressure unknowns of cell `c` (indices into the pressure block) and how many.
    #[inline]
    pub fn cell_pressure(&self, c: usize) -> ([usize; 4], usize) {
        match self.pressure {
            PressureSpace::Q1 => {
                let (i, j) = (c % self.nx, c / self.nx);
                let n = |i: usize, j: usize| j * (self.nx + 1) + i;
                ([n(i, j), n(i + 1, j), n(i, j + 1), n(i + 1, j + 1)], 4)
            }
            PressureSpace::P1Disc => ([3 * c, 3 * c + 1, 3 * c + 2, 0], 3),
        }
    }

    /// Pressure basis values at `(ξ, η)` in the order of [`DofMap::cell_pressure`].
    #[inline]
    pub fn pressure_basis(&self, xi: f64, eta: f64) -> [f64; 4] {
        match self.pressure {
            PressureSpace::Q1 => basis::q1(xi, eta),
            PressureSpace::P1Disc => {
                let b = basis::p1disc(xi, eta);
                [b[0], b[1], b[2], 0.0]
            }
        }
    }

    /// Physical position (in the mesh's units) of every Q2 node.
    pub fn velocity_node_positions(&self, geometry: &Geometry) -> Vec<[f64; 2]> {
        let (nx, ny) = (self.nx, self.ny);
        let mut out = vec![[0.0; 2]; self.velocity_nodes];
        for big_j in 0..=2 * ny {
            for big_i in 0..=2 * nx {
                let i = (big_i / 2).min(nx - 1);
                let j = (big_j / 2).min(ny - 1);
                let xi = 0.5 * (big_i - 2 * i) as f64;
                let eta = 0.5 * (big_j - 2 * j) as f64;
                out[self.lattice_node(big_i, big_j)] = geometry.map(j * nx + i, xi, eta);
            }
        }
        out
    }
}

/// The bilinear cell geometry, with lengths scaled by `1/length_scale`.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// Corner coordinates of every cell (counter-clockwise), scaled.
    pub corners: Vec<[[f64; 2]; 4]>,
}

/// The geometry map evaluated at a reference point.
#[derive(Clone, Copy, Debug)]
pub struct MappedPoint {
    pub x: [f64; 2],
    /// `det J`.
    pub det: f64,
    /// `J⁻ᵀ` as rows: `∇N = inv_t · ∇̂N`.
    pub inv_t: [[f64; 2]; 2],
}

impl Geometry {
    pub fn new(mesh: &QuadMesh, length_scale: f64) -> Self {
        let corners = mesh
            .cells
            .iter()
            .map(|cell| {
                let mut c = [[0.0; 2]; 4];
                for (k, &n) in cell.iter().enumerate() {
                    c[k] = [
                        mesh.nodes[n][0] / length_scale,
                        mesh.nodes[n][1] / length_scale,
                    ];
                }
                c
            })
            .collect();
        Geometry { corners }
    }

    /// `x(ξ, η)` in cell `c`.
    #[inline]
    pub fn map(&self, c: usize, xi: f64, eta: f64) -> [f64; 2] {
        let p = &self.corners[c];
        let w = [
            (1.0 - xi) * (1.0 - eta),
            xi * (1.0 - eta),
            xi * eta,
            (1.0 - xi) * eta,
        ];
        let mut x = [0.0; 2];
        for k in 0..4 {
            x[0] += w[k] * p[k][0];
            x[1] += w[k] * p[k][1];
        }
        x
    }

    /// Position, Jacobian determinant and inverse transpose Jacobian at `(ξ, η)` of cell `c`.
    #[inline]
    pub fn eval(&self, c: usize, xi: f64, eta: f64) -> MappedPoint {
        let p = &self.corners[c];
        let dxi = [-(1.0 - eta), 1.0 - eta, eta, -eta];
        let deta = [-(1.0 - xi), -xi, xi, 1.0 - xi];
        let mut j = [[0.0; 2]; 2]; // j[r][s] = ∂x_r/∂ξ_s
        for k in 0..4 {
            for r in 0..2 {
                j[r][0] += dxi[k] * p[k][r];
                j[r][1] += deta[k] * p[k][r];
            }
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        // J⁻¹ = [[j11, −j01], [−j10, j00]]/det; J⁻ᵀ = [[j11, −j10], [−j01, j00]]/det.
        let inv_t = [
            [j[1][1] / det, -j[1][0] / det],
            [-j[0][1] / det, j[0][0] / det],
        ];
        MappedPoint {
            x: self.map(c, xi, eta),
            det,
            inv_t,
        }
    }
}

/// Physical gradient `J⁻ᵀ ∇̂N`.
#[inline]
pub fn physical_gradient(inv_t: &[[f64; 2]; 2], d: [f64; 2]) -> [f64; 2] {
    [
        inv_t[0][0] * d[0] + inv_t[0][1] * d[1],
        inv_t[1][0] * d[0] + inv_t[1][1] * d[1],
    ]
}
