//! `capsule mesh CASE -o DIR`: write the mesh of a case (docs/ARCHITECTURE.md, "The mesh").

use std::path::PathBuf;

/// Arguments of `capsule mesh`.
#[derive(Debug, clap::Args)]
pub struct MeshArgs {
    /// The case file (TOML).
    pub case: PathBuf,
    /// Directory to write into (created if missing).
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

pub fn execute(args: &MeshArgs) -> anyhow::Result<()> {
    anyhow::bail!("{}: `capsule mesh` is not built yet", args.case.display())
}
