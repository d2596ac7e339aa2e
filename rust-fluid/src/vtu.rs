//! ASCII VTU output (ParaView) of the committed fields: the Q1 mesh (vertices and quads, in
//! metres) with the velocity (m/s) and pressure (Pa) at the vertices. For P1disc the vertex
//! pressure is the mean of the adjacent cells' values at that vertex.

use crate::solver::ChannelFlow;
use crate::FluidError;
use std::fmt::Write as _;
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

    /// Write the committed u and p to `path` (ASCII VTU, the committed time as `TimeValue`).
    pub fn write_vtu(&self, path: &Path) -> Result<(), FluidError> {
        let (u, p) = self.vertex_fields(&self.committed.u);
        let mesh = &self.mesh;
        let mut s = String::new();
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        let _ = writeln!(
            s,
            "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
        );
        let _ = writeln!(s, "<UnstructuredGrid>");
        let _ = writeln!(
            s,
            "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" \
             format=\"ascii\">{:.12e}</DataArray></FieldData>",
            self.committed.time
        );
        let _ = writeln!(
            s,
            "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            mesh.nodes.len(),
            mesh.cells.len()
        );
        let _ = writeln!(s, "<PointData Scalars=\"p\" Vectors=\"u\">");
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"u\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for v in &u {
            let _ = writeln!(s, "{:.12e} {:.12e} 0", v[0], v[1]);
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"p\" format=\"ascii\">"
        );
        for v in &p {
            let _ = writeln!(s, "{v:.12e}");
        }
        let _ = writeln!(s, "</DataArray>\n</PointData>");
        let _ = writeln!(
            s,
            "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for n in &mesh.nodes {
            let _ = writeln!(s, "{:.12e} {:.12e} 0", n[0], n[1]);
        }
        let _ = writeln!(s, "</DataArray>\n</Points>\n<Cells>");
        let _ = writeln!(
            s,
            "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
        );
        for c in &mesh.cells {
            let _ = writeln!(s, "{} {} {} {}", c[0], c[1], c[2], c[3]);
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(
            s,
            "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
        );
        for k in 0..mesh.cells.len() {
            let _ = writeln!(s, "{}", 4 * (k + 1));
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(
            s,
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
        );
        for _ in 0..mesh.cells.len() {
            let _ = writeln!(s, "9");
        }
        let _ = writeln!(
            s,
            "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>"
        );
        std::fs::write(path, s).map_err(|source| FluidError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
