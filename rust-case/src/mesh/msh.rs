//! The mesh file both solvers read: gmsh MSH 2.2 ASCII (docs/ARCHITECTURE.md, "The mesh").
//!
//! Lengths in metres. Nodes are written in the index order `n = j·(nx+1) + i` (gmsh tag
//! `n + 1`), then the elements: the boundary lines in the order of the boundary walk
//! (symmetry or lower wall, outlet, wall, inlet) with physical = elementary tag = facet marker 1–4, then the
//! quads in the order `c = j·nx + i`, counter-clockwise, tag [`CELL_TAG`]. `$PhysicalNames`
//! names the tags. A section `$CapsuleChannel` (module `channel_section`) holds the channel and
//! `nx ny`, so that the file can be read back into a [`QuadMesh`]; gmsh and meshio skip
//! sections they do not know (the MSH format says so).
//!
//! Coordinates are written with Rust's shortest round-trip representation: reading the file
//! gives the same `f64` bits (meshio too), so a checksum of what was read equals that of what
//! was written.
//!
//! [`QuadMesh::read_msh`] reads what [`QuadMesh::write_msh`] writes and checks it against the
//! structured mesh that its `$CapsuleChannel` describes: the same nodes (to 1e-12 of L), the
//! same cells, the same boundary facets with the same markers.

use super::{FacetMarker, QuadMesh, CELL_TAG};
use crate::case::MeshSpec;
use crate::channel::Channel;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod channel_section;

/// The most rows of a wall table in `$CapsuleChannel` (the case's own limit).
pub const MAX_TABLE_ROWS: usize = crate::case::WALL_FILE_MAX_ROWS;

/// A mesh file that cannot be written or used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file is not the MSH 2.2 ASCII this project writes.
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Format {
        path: PathBuf,
        line: Option<usize>,
        message: String,
    },
    /// The file parses but is not the structured channel mesh it says it is.
    #[error("{}: {message}", path.display())]
    Mismatch { path: PathBuf, message: String },
}

impl MeshError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        MeshError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl QuadMesh {
    /// The text of the MSH 2.2 file.
    pub fn to_msh_string(&self) -> String {
        let mut s = String::new();
        s.push_str("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
        s.push_str("$PhysicalNames\n5\n");
        for m in FacetMarker::ALL {
            let _ = writeln!(s, "1 {} \"{}\"", m.tag(), m.name());
        }
        let _ = writeln!(s, "2 {CELL_TAG} \"fluid\"");
        s.push_str("$EndPhysicalNames\n");
        channel_section::write(&mut s, &self.channel, self.nx, self.ny);
        let _ = writeln!(s, "$Nodes\n{}", self.nodes.len());
        for (k, [x, y]) in self.nodes.iter().enumerate() {
            let _ = writeln!(s, "{} {x:e} {y:e} 0", k + 1);
        }
        s.push_str("$EndNodes\n");
        let _ = writeln!(s, "$Elements\n{}", self.facets.len() + self.cells.len());
        let mut id = 0;
        for ([a, b], marker) in &self.facets {
            id += 1;
            let t = marker.tag();
            let _ = writeln!(s, "{id} 1 2 {t} {t} {} {}", a + 1, b + 1);
        }
        for [a, b, c, d] in &self.cells {
            id += 1;
            let _ = writeln!(
                s,
                "{id} 3 2 {CELL_TAG} {CELL_TAG} {} {} {} {}",
                a + 1,
                b + 1,
                c + 1,
                d + 1
            );
        }
        s.push_str("$EndElements\n");
        s
    }

    /// Write the mesh as gmsh MSH 2.2 ASCII (metres).
    pub fn write_msh(&self, path: impl AsRef<Path>) -> Result<(), MeshError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_msh_string()).map_err(|e| MeshError::io(path, e))
    }

    /// Read a mesh written by [`QuadMesh::write_msh`], checking it against the structured
    /// mesh of its `$CapsuleChannel`.
    pub fn read_msh(path: impl AsRef<Path>) -> Result<QuadMesh, MeshError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| MeshError::io(path, e))?;
        QuadMesh::from_msh_str(&text, path)
    }

    /// [`QuadMesh::read_msh`] from the text of the file; `path` names it in messages.
    pub fn from_msh_str(text: &str, path: impl AsRef<Path>) -> Result<QuadMesh, MeshError> {
        let path = path.as_ref();
        let file = Parser::new(text, path).parse()?;
        let expected = QuadMesh::channel(&file.channel, &file.spec);
        check_structure(path, &file, &expected)?;
        Ok(QuadMesh {
            channel: file.channel.clone(),
            nx: file.spec.nx,
            ny: file.spec.ny,
            nodes: file.nodes,
            cells: file.cells,
            facets: file.facets,
        })
    }
}

/// What a file holds, before the structure is checked.
struct MshFile {
    channel: Channel,
    spec: MeshSpec,
    nodes: Vec<[f64; 2]>,
    cells: Vec<[usize; 4]>,
    facets: Vec<([usize; 2], FacetMarker)>,
}

fn mismatch(path: &Path, message: String) -> MeshError {
    MeshError::Mismatch {
        path: path.to_path_buf(),
        message,
    }
}

fn check_structure(path: &Path, file: &MshFile, expected: &QuadMesh) -> Result<(), MeshError> {
    let (nx, ny) = (file.spec.nx, file.spec.ny);
    if file.nodes.len() != expected.nodes.len() || file.cells.len() != expected.cells.len() {
        return Err(mismatch(
            path,
            format!(
                "{} nodes and {} quads, expected {} and {} for the {nx} × {ny} mesh of the \
                 {} channel of $CapsuleChannel",
                file.nodes.len(),
                file.cells.len(),
                expected.nodes.len(),
                expected.cells.len(),
                expected.domain().name()
            ),
        ));
    }
    let tol = 1e-12 * file.channel.length;
    for (n, (a, b)) in file.nodes.iter().zip(&expected.nodes).enumerate() {
        if (a[0] - b[0]).abs() > tol || (a[1] - b[1]).abs() > tol {
            return Err(mismatch(
                path,
                format!(
                    "node {} at ({:e}, {:e}) m, expected ({:e}, {:e}) m: node (i, j) = ({}, {}) \
                     is not at (x_i, (j − j_axis)/ny·H(x_i)) of the {} channel",
                    n + 1,
                    a[0],
                    a[1],
                    b[0],
                    b[1],
                    n % (nx + 1),
                    n / (nx + 1),
                    expected.domain().name()
                ),
            ));
        }
    }
    if let Some(c) = (0..file.cells.len()).find(|&c| file.cells[c] != expected.cells[c]) {
        return Err(mismatch(
            path,
            format!(
                "quad {} has nodes {:?}, expected {:?} (c = j·nx + i, counter-clockwise, 1-based)",
                c + 1,
                file.cells[c].map(|n| n + 1),
                expected.cells[c].map(|n| n + 1)
            ),
        ));
    }
    let key = |f: &([usize; 2], FacetMarker)| {
        let [a, b] = f.0;
        (a.min(b), a.max(b), f.1.tag())
    };
    let mut got: Vec<_> = file.facets.iter().map(key).collect();
    let mut want: Vec<_> = expected.facets.iter().map(key).collect();
    got.sort_unstable();
    want.sort_unstable();
    if got != want {
        let count =
            |v: &[(usize, usize, u8)], m: FacetMarker| v.iter().filter(|f| f.2 == m.tag()).count();
        let counts: Vec<String> = FacetMarker::ALL
            .iter()
            .map(|&m| format!("{} {}/{}", m.name(), count(&got, m), count(&want, m)))
            .collect();
        return Err(mismatch(
            path,
            format!(
                "the boundary lines are not the boundary of the structured mesh with its \
                 markers (found/expected per marker: {})",
                counts.join(", ")
            ),
        ));
    }
    Ok(())
}

struct Parser<'a> {
    path: &'a Path,
    lines: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let lines = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty())
            .collect();
        Parser {
            path,
            lines,
            pos: 0,
        }
    }

    fn error(&self, line: Option<usize>, message: impl Into<String>) -> MeshError {
        MeshError::Format {
            path: self.path.to_path_buf(),
            line,
            message: message.into(),
        }
    }

    /// The next non-blank line, or an error naming what was expected.
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        let l =
            self.lines.get(self.pos).copied().ok_or_else(|| {
                self.error(None, format!("the file ends where {what} was expected"))
            })?;
        self.pos += 1;
        Ok(l)
    }

    fn numbers<T: std::str::FromStr>(
        &self,
        line: (usize, &str),
        count: usize,
        what: &str,
    ) -> Result<Vec<T>, MeshError> {
        let v: Result<Vec<T>, _> = line.1.split_whitespace().map(str::parse).collect();
        match v {
            Ok(v) if v.len() == count => Ok(v),
            _ => Err(self.error(
                Some(line.0),
                format!("expected {what} ({count} numbers), found `{}`", line.1),
            )),
        }
    }

    fn count(&mut self, what: &str) -> Result<usize, MeshError> {
        let line = self.next(what)?;
        Ok(self.numbers::<usize>(line, 1, what)?[0])
    }

    fn end(&mut self, section: &str) -> Result<(), MeshError> {
        let line = self.next(&format!("$End{section}"))?;
        if line.1 != format!("$End{section}") {
            return Err(self.error(
                Some(line.0),
                format!("expected $End{section}, found `{}`", line.1),
            ));
        }
        Ok(())
    }

    fn parse(mut self) -> Result<MshFile, MeshError> {
        let mut format = false;
        let mut channel: Option<(Channel, MeshSpec)> = None;
        let mut nodes: Option<Vec<[f64; 2]>> = None;
        let mut elements = None;
        while self.pos < self.lines.len() {
            let (n, header) = self.next("a section")?;
            let Some(name) = header.strip_prefix('$') else {
                return Err(self.error(Some(n), format!("expected a $Section, found `{header}`")));
            };
            match name {
                "MeshFormat" => {
                    let line = self.next("the format line")?;
                    let f: Vec<&str> = line.1.split_whitespace().collect();
                    if f.len() != 3 || !f[0].starts_with("2.") || f[1] != "0" {
                        return Err(self.error(
                            Some(line.0),
                            format!("expected MSH 2.2 ASCII (`2.2 0 8`), found `{}`", line.1),
                        ));
                    }
                    self.end(name)?;
                    format = true;
                }
                "CapsuleChannel" => {
                    channel = Some(self.channel_section()?);
                    self.end(name)?;
                }
                "Nodes" => {
                    let count = self.count("the number of nodes")?;
                    let mut v = Vec::with_capacity(count);
                    for k in 0..count {
                        let line = self.next("a node")?;
                        let f: Vec<f64> = self.numbers(line, 4, "`tag x y z`")?;
                        if f[0] != (k + 1) as f64 {
                            return Err(self.error(
                                Some(line.0),
                                format!(
                                    "node tag {}, expected {} (tags 1..N in order)",
                                    f[0],
                                    k + 1
                                ),
                            ));
                        }
                        if !(f[1].is_finite() && f[2].is_finite()) || f[3] != 0.0 {
                            return Err(self.error(
                                Some(line.0),
                                format!(
                                    "expected a finite node in the plane z = 0, found `{}`",
                                    line.1
                                ),
                            ));
                        }
                        v.push([f[1], f[2]]);
                    }
                    self.end(name)?;
                    nodes = Some(v);
                }
                "Elements" => {
                    elements = Some(self.elements(nodes.as_ref().map_or(0, Vec::len))?);
                    self.end(name)?;
                }
                _ => {
                    // $PhysicalNames and anything else: skipped, as gmsh and meshio do.
                    let end = format!("$End{name}");
                    while self.next(&end)?.1 != end {}
                }
            }
        }
        if !format {
            return Err(self.error(None, "no $MeshFormat section: not a gmsh MSH file"));
        }
        let Some((channel, spec)) = channel else {
            return Err(self.error(
                None,
                "no $CapsuleChannel section: not a mesh written by `capsule mesh` (the \
                 structured channel mesh cannot be rebuilt from it)",
            ));
        };
        let nodes = nodes.ok_or_else(|| self.error(None, "no $Nodes section"))?;
        let (cells, facets) = elements.ok_or_else(|| self.error(None, "no $Elements section"))?;
        Ok(MshFile {
            channel,
            spec,
            nodes,
            cells,
            facets,
        })
    }

    /// The elements: 2-node lines tagged with a facet marker and 4-node quads tagged
    /// `CELL_TAG`, each with the two tags (physical, elementary) and 1-based node tags.
    #[allow(clippy::type_complexity)]
    fn elements(
        &mut self,
        n_nodes: usize,
    ) -> Result<(Vec<[usize; 4]>, Vec<([usize; 2], FacetMarker)>), MeshError> {
        let count = self.count("the number of elements")?;
        let (mut cells, mut facets) = (Vec::new(), Vec::new());
        for _ in 0..count {
            let line = self.next("an element")?;
            let f: Vec<usize> = line
                .1
                .split_whitespace()
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    self.error(
                        Some(line.0),
                        format!("expected integers, found `{}`", line.1),
                    )
                })?;
            if f.len() < 3 || f[2] != 2 || f.len() < 5 {
                return Err(self.error(
                    Some(line.0),
                    format!(
                        "expected `id type 2 physical elementary nodes...`, found `{}`",
                        line.1
                    ),
                ));
            }
            let (kind, physical, elementary) = (f[1], f[3], f[4]);
            let node_tags = &f[5..];
            if node_tags.iter().any(|&t| t == 0 || t > n_nodes) {
                return Err(self.error(
                    Some(line.0),
                    format!(
                        "node tags outside 1..{n_nodes} (the $Nodes come first): `{}`",
                        line.1
                    ),
                ));
            }
            let node = |k: usize| node_tags[k] - 1;
            if physical != elementary {
                return Err(self.error(
                    Some(line.0),
                    format!("physical tag {physical} ≠ elementary tag {elementary}"),
                ));
            }
            match (kind, node_tags.len()) {
                (1, 2) => {
                    let marker = FacetMarker::ALL
                        .into_iter()
                        .find(|m| m.tag() as usize == physical)
                        .ok_or_else(|| {
                            self.error(
                                Some(line.0),
                                format!(
                                    "boundary line with tag {physical}, expected a facet \
                                     marker 1 (inlet), 2 (outlet), 3 (wall) or 4 (symmetry)"
                                ),
                            )
                        })?;
                    facets.push(([node(0), node(1)], marker));
                }
                (3, 4) => {
                    if physical != CELL_TAG as usize {
                        return Err(self.error(
                            Some(line.0),
                            format!("quad with tag {physical}, expected {CELL_TAG}"),
                        ));
                    }
                    cells.push([node(0), node(1), node(2), node(3)]);
                }
                _ => {
                    return Err(self.error(
                        Some(line.0),
                        format!(
                            "element type {kind} with {} nodes: expected 2-node lines (1) and \
                             4-node quads (3)",
                            node_tags.len()
                        ),
                    ))
                }
            }
        }
        Ok((cells, facets))
    }
}
