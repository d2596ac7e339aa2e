//! `capsule mesh CASE -o DIR`: write the mesh of a case (docs/ARCHITECTURE.md, "The mesh"):
//! `mesh.msh` (gmsh MSH 2.2, read by both solvers), `mesh.vtu` and `facets.vtu` (ParaView),
//! `mesh_checksum.json`. The written `mesh.msh` is read back and its checksum compared before
//! the command reports success.

use anyhow::Context;
use capsule_case::case::Case;
use capsule_case::mesh::{FacetMarker, MeshChecksum, QuadMesh};
use std::path::PathBuf;

/// Arguments of `capsule mesh`.
#[derive(Debug, clap::Args)]
pub struct MeshArgs {
    /// The case file (TOML).
    pub case: PathBuf,
    /// Directory to write into (created if missing).
    #[arg(short = 'o', long = "out", value_name = "DIR")]
    pub out: PathBuf,
}

pub fn execute(args: &MeshArgs) -> anyhow::Result<()> {
    let case = Case::from_file(&args.case)?;
    let mesh = case.quad_mesh();
    let dir = &args.out;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the mesh directory {}", dir.display()))?;
    let msh = dir.join("mesh.msh");
    let vtu = dir.join("mesh.vtu");
    let facets = dir.join("facets.vtu");
    let json = dir.join("mesh_checksum.json");
    mesh.write_msh(&msh)?;
    mesh.write_vtu(&vtu)?;
    mesh.write_facets_vtu(&facets)?;
    let checksum = MeshChecksum::of(&mesh);
    checksum.write_json(&json)?;

    let back = QuadMesh::read_msh(&msh).context("reading back the mesh just written")?;
    let differences = MeshChecksum::of(&back).differences(&checksum, 1e-12);
    if !differences.is_empty() {
        anyhow::bail!(
            "{}: read back, its checksum differs from the mesh written: {}",
            msh.display(),
            differences.join("; ")
        );
    }

    let counts: Vec<String> = FacetMarker::ALL
        .iter()
        .map(|&m| format!("{} {}", m.name(), checksum.facets.get(m)))
        .collect();
    let mut text = format!(
        "mesh of `{}` ({} channel): {} × {} cells, {} nodes; boundary facets {}\n",
        case.name,
        mesh.domain().name(),
        mesh.nx,
        mesh.rows(),
        checksum.nodes,
        counts.join(", ")
    );
    for (path, what) in [
        (
            &msh,
            "gmsh MSH 2.2 ASCII, metres: the mesh both solvers read",
        ),
        (&vtu, "the quads, for ParaView"),
        (&facets, "the boundary lines with `marker`, for ParaView"),
        (
            &json,
            "the checksum both solvers compare (read back: equal)",
        ),
    ] {
        text += &format!("  wrote {}  ({what})\n", path.display());
    }
    super::print(&text)
}
