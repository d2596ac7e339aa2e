//! VTU output (ParaView) of the committed fields: the Q1 mesh (vertices and quads, in metres)
//! with the velocity (m/s) and pressure (Pa) at the vertices, written by the mesh's VTU writer
//! (`capsule_case::mesh::vtu`). For P1disc the vertex
//! pressure is the mean of the adjacent cells' values at that vertex.

use crate::solver::ChannelFlow;
use crate::FluidError;
use capsule_case::mesh::vtu::PointArray;
use std::path::Path;

impl ChannelFlow {
    /// Velocity and pressure of a full scaled solution at the mesh vertices (SI).
    pub fn vertex_fields(&self, x: &[f64]) -> (Vec<[f64; 2]>, Vec<f64>) {
        let dofs = self.dofs();
        let (nx, ny) = (dofs.nx, dofs.ny);
        let pscale = self.settings.viscosity / self.scale;
        let mut u = Vec::with_capacity(self.mesh.nodes.len());
        let mut p = vec![0.0; self.mesh.nodes.len()];
        let mut count = vec![0usize; self.mesh.nodes.len()];
        for j in 0..=ny {
            for i in 0..=nx {
                let n = dofs.lattice_node(2 * i, 2 * j);
                u.push([x[dofs.velocity_dof(n, 0)], x[dofs.velocity_dof(n, 1)]]);
            }
        }
        for c in 0..nx * ny {
            let (i, j) = (c % nx, c / nx);
            let (pd, np) = dofs.cell_pressure(c);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let psi = dofs.pressure_basis(dx as f64, dy as f64);
                let v: f64 = (0..np).map(|k| psi[k] * x[dofs.pressure_dof(pd[k])]).sum();
                let node = (j + dy) * (nx + 1) + i + dx;
                p[node] += v * pscale;
                count[node] += 1;
            }
        }
        p.iter_mut().zip(&count).for_each(|(v, &c)| *v /= c as f64);
        (u, p)
    }

    /// Write the committed u and p to `path` (ASCII VTU through the mesh's writer, the
    /// committed time as `TimeValue`).
    pub fn write_vtu(&self, path: &Path) -> Result<(), FluidError> {
        let (u, p) = self.vertex_fields(&self.committed.u);
        let mut grid = self.mesh.vtu_grid();
        grid.point_data = vec![("p", PointArray::Scalar(&p)), ("u", PointArray::Vector(&u))];
        grid.time = Some(self.committed.time);
        std::fs::write(path, grid.to_xml()).map_err(|source| FluidError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
