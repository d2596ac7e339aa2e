//! The one mesh both fluid solvers use: the structured mapped quad mesh of the half or the
//! full channel (docs/ARCHITECTURE.md, "The mesh").
//!
//! `ny` is always the number of cells between the axis and the wall. In the half channel
//! node `(i, j)`, `0 ≤ j ≤ ny`, sits at `x_i = i·L/nx`, `y_j = (j/ny)·H(x_i)` with `H` the
//! wall (Eq. 1 or another profile, `crate::channel`); in the full channel there are
//! `2·ny` rows and node `(i, j)`, `0 ≤ j ≤ 2ny`, sits at `y_j = ((j − ny)/ny)·H(x_i)`: the half
//! mesh (rows `ny..2ny`) and its mirror image (rows `0..ny`), node `(i, ny − k)` at exactly
//! `−y` of node `(i, ny + k)`.
//! The geometry is bilinear: cell edges are straight chords, so higher-order nodes lie on the
//! chords, not on the cosine. Boundary facets are listed by walking the boundary of the
//! structured grid, never found by a geometric predicate on the wall (docs/PHYSICS.md §4).

use crate::case::MeshSpec;
use crate::channel::{Channel, Domain};
use serde::Serialize;

pub mod checksum;
pub mod msh;
pub mod vtu;

pub use checksum::MeshChecksum;
pub use msh::MeshError;

/// Boundary markers, as stored in the mesh files (gmsh physical tags).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[repr(u8)]
pub enum FacetMarker {
    /// x = 0, parabolic inflow (Eq. 12).
    Inlet = 1,
    /// x = L, `n·∇u = 0`, p = 0 (Eq. 13).
    Outlet = 2,
    /// y = H(x) (and y = −H(x) in the full channel), no slip.
    Wall = 3,
    /// y = 0, v = 0 and zero tangential stress (Eq. 14); the half channel only.
    Symmetry = 4,
}

impl FacetMarker {
    pub const ALL: [FacetMarker; 4] = [Self::Inlet, Self::Outlet, Self::Wall, Self::Symmetry];

    pub fn tag(self) -> u8 {
        self as u8
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Inlet => "inlet",
            Self::Outlet => "outlet",
            Self::Wall => "wall",
            Self::Symmetry => "symmetry",
        }
    }
}

/// Physical tag of the quadrilateral cells in the mesh files.
pub const CELL_TAG: u8 = 10;

/// A point located in the mesh: its cell and its reference coordinates `(ξ, η) ∈ [0, 1]²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    pub cell: usize,
    pub xi: f64,
    pub eta: f64,
}

/// The structured mapped quad mesh. Lengths in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadMesh {
    /// The channel, its `domain` resolved (`Half` or `Full`, never `Auto`).
    pub channel: Channel,
    pub nx: usize,
    /// Cells between the axis and the wall; the mesh has [`QuadMesh::rows`] rows.
    pub ny: usize,
    /// Node `n = j·(nx+1) + i` at `(x_i, y_j)`, `0 ≤ j ≤ rows`.
    pub nodes: Vec<[f64; 2]>,
    /// Cell `c = j·nx + i`, nodes counter-clockwise from `(i, j)`.
    pub cells: Vec<[usize; 4]>,
    /// Boundary facets (node pairs, in the counter-clockwise sense of the domain boundary).
    pub facets: Vec<([usize; 2], FacetMarker)>,
}

impl QuadMesh {
    /// Build the mesh of the channel's domain with `spec.nx` cells along x and `spec.ny`
    /// between the axis and the wall (`channel.domain = Auto` meshes the half channel).
    pub fn channel(channel: &Channel, spec: &MeshSpec) -> Self {
        let domain = channel.domain.meshed();
        let channel = channel.clone().with_domain(domain);
        let (nx, ny) = (spec.nx, spec.ny);
        let rows = domain.rows(ny);
        let offset = rows - ny;
        let node = |i: usize, j: usize| j * (nx + 1) + i;
        let mut nodes = Vec::with_capacity((nx + 1) * (rows + 1));
        for j in 0..=rows {
            for i in 0..=nx {
                let x = Self::column_x(&channel, nx, i);
                // (j − offset)/ny·H, written so that the mirror rows are exact negatives.
                let y = if j >= offset {
                    ((j - offset) as f64 / ny as f64) * channel.height(x)
                } else {
                    -(((offset - j) as f64 / ny as f64) * channel.height(x))
                };
                nodes.push([x, y]);
            }
        }
        let mut cells = Vec::with_capacity(nx * rows);
        for j in 0..rows {
            for i in 0..nx {
                cells.push([
                    node(i, j),
                    node(i + 1, j),
                    node(i + 1, j + 1),
                    node(i, j + 1),
                ]);
            }
        }
        // Walk the boundary counter-clockwise: bottom (the symmetry plane, or the lower wall
        // of the full channel), outlet, wall, inlet.
        let bottom = match domain {
            Domain::Full => FacetMarker::Wall,
            _ => FacetMarker::Symmetry,
        };
        let mut facets = Vec::with_capacity(2 * (nx + rows));
        for i in 0..nx {
            facets.push(([node(i, 0), node(i + 1, 0)], bottom));
        }
        for j in 0..rows {
            facets.push(([node(nx, j), node(nx, j + 1)], FacetMarker::Outlet));
        }
        for i in (0..nx).rev() {
            facets.push(([node(i + 1, rows), node(i, rows)], FacetMarker::Wall));
        }
        for j in (0..rows).rev() {
            facets.push(([node(0, j + 1), node(0, j)], FacetMarker::Inlet));
        }
        QuadMesh {
            channel,
            nx,
            ny,
            nodes,
            cells,
            facets,
        }
    }

    /// The simulated domain (`Half` or `Full`).
    pub fn domain(&self) -> Domain {
        self.channel.domain
    }

    /// Rows of cells across the domain: `ny` (half) or `2·ny` (full).
    pub fn rows(&self) -> usize {
        self.domain().rows(self.ny)
    }

    /// Height of the inlet, `H(0)` from the axis or the lower wall: `Hs` (half) or `2Hs`
    /// (full). The mean inlet pressure is `(1/inlet height) ∫_inlet p dy`.
    pub fn inlet_height(&self) -> f64 {
        self.channel.hs * (self.rows() / self.ny) as f64
    }

    /// The row of the axis `y = 0`: 0 in the half channel, `ny` in the full one.
    pub fn axis_row(&self) -> usize {
        self.rows() - self.ny
    }

    fn column_x(channel: &Channel, nx: usize, i: usize) -> f64 {
        if i == nx {
            channel.length
        } else {
            i as f64 * channel.length / nx as f64
        }
    }

    /// Height of the straight chord of the wall over column `i` at `x` (bilinear geometry).
    pub fn chord_height(&self, i: usize, x: f64) -> f64 {
        let x0 = Self::column_x(&self.channel, self.nx, i);
        let x1 = Self::column_x(&self.channel, self.nx, i + 1);
        let s = (x - x0) / (x1 - x0);
        (1.0 - s) * self.channel.height(x0) + s * self.channel.height(x1)
    }

    /// The cell containing `(x, y)` and the reference coordinates there, found exactly from
    /// the structure: vertical edges give the column, the chord height gives the row,
    /// `t = y·ny/Hc(x) + axis_row` (so `y < 0` is in the lower half of the full channel).
    /// Points on the boundary belong to the domain; `None` outside it.
    pub fn locate(&self, x: f64, y: f64) -> Option<Location> {
        let l = self.channel.length;
        if !(0.0..=l).contains(&x) || y.is_nan() {
            return None;
        }
        let s = x * self.nx as f64 / l;
        let i = (s.floor() as usize).min(self.nx - 1);
        let hc = self.chord_height(i, x);
        let t = y * self.ny as f64 / hc + self.axis_row() as f64;
        let rows = self.rows();
        if !(0.0..=rows as f64).contains(&t) {
            return None;
        }
        let j = (t.floor() as usize).min(rows - 1);
        Some(Location {
            cell: j * self.nx + i,
            xi: s - i as f64,
            eta: t - j as f64,
        })
    }

    /// Cell size range `(min, max)` over the mesh: the smaller and larger of `Δx = L/nx` and
    /// `Δy = H/ny` at the throat and the inlet.
    pub fn cell_size_range(&self) -> (f64, f64) {
        let dx = self.channel.length / self.nx as f64;
        let dy_min = self.channel.h0 / self.ny as f64;
        let dy_max = self.channel.max_height() / self.ny as f64;
        (dx.min(dy_min), dx.max(dy_max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(nx: usize, ny: usize) -> QuadMesh {
        let c = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
        QuadMesh::channel(&c, &MeshSpec { nx, ny })
    }

    #[test]
    fn counts_and_orientation() {
        let m = mesh(12, 4);
        assert_eq!(m.nodes.len(), 13 * 5);
        assert_eq!(m.cells.len(), 48);
        assert_eq!(m.facets.len(), 2 * (12 + 4));
        for c in &m.cells {
            let p: Vec<[f64; 2]> = c.iter().map(|&n| m.nodes[n]).collect();
            let mut a = 0.0;
            for k in 0..4 {
                let (p0, p1) = (p[k], p[(k + 1) % 4]);
                a += p0[0] * p1[1] - p1[0] * p0[1];
            }
            assert!(a > 0.0, "cell not counter-clockwise");
        }
    }

    #[test]
    fn wall_facets_lie_on_the_wall_nodes() {
        let m = mesh(24, 3);
        for (f, marker) in &m.facets {
            if *marker == FacetMarker::Wall {
                for &n in f {
                    let [x, y] = m.nodes[n];
                    assert!((y - m.channel.height(x)).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn locate_inverts_the_bilinear_map() {
        let m = mesh(10, 5);
        for (c, cell) in m.cells.iter().enumerate() {
            for &(xi, eta) in &[(0.25, 0.5), (0.9, 0.1), (0.5, 0.99)] {
                let p: Vec<[f64; 2]> = cell.iter().map(|&n| m.nodes[n]).collect();
                let w = [
                    (1.0 - xi) * (1.0 - eta),
                    xi * (1.0 - eta),
                    xi * eta,
                    (1.0 - xi) * eta,
                ];
                let x: f64 = (0..4).map(|k| w[k] * p[k][0]).sum();
                let y: f64 = (0..4).map(|k| w[k] * p[k][1]).sum();
                let loc = m.locate(x, y).expect("inside");
                assert_eq!(loc.cell, c);
                assert!((loc.xi - xi).abs() < 1e-12 && (loc.eta - eta).abs() < 1e-12);
            }
        }
        assert!(m.locate(1e-3, m.channel.height(1e-3) * 1.01).is_none());
        assert!(m.locate(-1e-9, 1e-4).is_none());
    }
}
