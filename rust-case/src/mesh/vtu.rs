//! ASCII VTU (VTK XML unstructured grid) files, for ParaView: the one writer of the project.
//! The mesh's quads (`mesh.vtu`, cell data `cell` = the cell index `c = j·nx + i`), its
//! boundary lines (`facets.vtu`, cell data `marker` = the facet marker 1–4), and the Rust
//! fluid's fields on the quads (point data `u`, `p` and the time as `TimeValue`:
//! `capsule_fluid::vtu`). Lengths in metres, z = 0; floats written in the shortest form that
//! reads back to the same double.

use super::msh::MeshError;
use super::QuadMesh;
use std::fmt::Write as _;
use std::path::Path;

/// VTK cell types used here.
const VTK_LINE: u8 = 3;
const VTK_QUAD: u8 = 9;

/// Values at the points: a scalar or an in-plane vector (written with z = 0) per point.
pub enum PointArray<'a> {
    Scalar(&'a [f64]),
    Vector(&'a [[f64; 2]]),
}

/// One unstructured grid: points, cells of one VTK type, integer cell data, point data and
/// the time it holds.
pub struct VtuGrid<'a> {
    pub points: &'a [[f64; 2]],
    /// Each cell's point indices (all of the same length for the type).
    pub cells: Vec<&'a [usize]>,
    pub cell_type: u8,
    /// `(name, one value per cell)`.
    pub cell_data: Vec<(&'a str, Vec<i64>)>,
    /// `(name, one value per point)`.
    pub point_data: Vec<(&'a str, PointArray<'a>)>,
    /// Written as the field data `TimeValue` (what ParaView shows as the time).
    pub time: Option<f64>,
}

impl VtuGrid<'_> {
    /// The XML text.
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str(
            "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n",
        );
        s.push_str("<UnstructuredGrid>\n");
        if let Some(t) = self.time {
            let _ = writeln!(
                s,
                "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" \
                 NumberOfTuples=\"1\" format=\"ascii\">{t:e}</DataArray></FieldData>"
            );
        }
        let _ = writeln!(
            s,
            "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.points.len(),
            self.cells.len()
        );
        self.write_point_data(&mut s);
        s.push_str(
            "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        );
        for [x, y] in self.points {
            let _ = writeln!(s, "{x:e} {y:e} 0");
        }
        s.push_str("</DataArray>\n</Points>\n<Cells>\n");
        s.push_str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
        for c in &self.cells {
            let ids: Vec<String> = c.iter().map(usize::to_string).collect();
            let _ = writeln!(s, "{}", ids.join(" "));
        }
        s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
        let mut offset = 0;
        for c in &self.cells {
            offset += c.len();
            let _ = writeln!(s, "{offset}");
        }
        s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
        for _ in &self.cells {
            let _ = writeln!(s, "{}", self.cell_type);
        }
        s.push_str("</DataArray>\n</Cells>\n");
        if !self.cell_data.is_empty() {
            let _ = writeln!(s, "<CellData Scalars=\"{}\">", self.cell_data[0].0);
            for (name, values) in &self.cell_data {
                let _ = writeln!(
                    s,
                    "<DataArray type=\"Int32\" Name=\"{name}\" format=\"ascii\">"
                );
                for v in values {
                    let _ = writeln!(s, "{v}");
                }
                s.push_str("</DataArray>\n");
            }
            s.push_str("</CellData>\n");
        }
        s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
        s
    }

    fn write_point_data(&self, s: &mut String) {
        if self.point_data.is_empty() {
            return;
        }
        let first = |vector: bool| {
            self.point_data
                .iter()
                .find(|(_, a)| matches!(a, PointArray::Vector(_)) == vector)
                .map(|(n, _)| *n)
        };
        s.push_str("<PointData");
        if let Some(n) = first(false) {
            let _ = write!(s, " Scalars=\"{n}\"");
        }
        if let Some(n) = first(true) {
            let _ = write!(s, " Vectors=\"{n}\"");
        }
        s.push_str(">\n");
        for (name, array) in &self.point_data {
            match array {
                PointArray::Scalar(v) => {
                    let _ = writeln!(
                        s,
                        "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
                    );
                    for x in *v {
                        let _ = writeln!(s, "{x:e}");
                    }
                }
                PointArray::Vector(v) => {
                    let _ = writeln!(
                        s,
                        "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" \
                         format=\"ascii\">"
                    );
                    for [x, y] in *v {
                        let _ = writeln!(s, "{x:e} {y:e} 0");
                    }
                }
            }
            s.push_str("</DataArray>\n");
        }
        s.push_str("</PointData>\n");
    }

    pub fn write(&self, path: &Path) -> Result<(), MeshError> {
        std::fs::write(path, self.to_xml()).map_err(|e| MeshError::io(path, e))
    }
}

impl QuadMesh {
    /// The quads, with cell data `cell` (the index `c = j·nx + i`).
    pub fn vtu_grid(&self) -> VtuGrid<'_> {
        VtuGrid {
            points: &self.nodes,
            cells: self.cells.iter().map(|c| &c[..]).collect(),
            cell_type: VTK_QUAD,
            cell_data: vec![("cell", (0..self.cells.len() as i64).collect())],
            point_data: Vec::new(),
            time: None,
        }
    }

    /// The boundary lines, with cell data `marker` (1 inlet, 2 outlet, 3 wall, 4 symmetry).
    pub fn facets_vtu_grid(&self) -> VtuGrid<'_> {
        VtuGrid {
            points: &self.nodes,
            cells: self.facets.iter().map(|(f, _)| &f[..]).collect(),
            cell_type: VTK_LINE,
            cell_data: vec![(
                "marker",
                self.facets.iter().map(|(_, m)| m.tag() as i64).collect(),
            )],
            point_data: Vec::new(),
            time: None,
        }
    }

    /// Write the quads as ASCII VTU (`mesh.vtu`).
    pub fn write_vtu(&self, path: impl AsRef<Path>) -> Result<(), MeshError> {
        self.vtu_grid().write(path.as_ref())
    }

    /// Write the boundary lines with their markers as ASCII VTU (`facets.vtu`).
    pub fn write_facets_vtu(&self, path: impl AsRef<Path>) -> Result<(), MeshError> {
        self.facets_vtu_grid().write(path.as_ref())
    }
}
