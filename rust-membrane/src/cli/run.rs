//! `capsule run CASE`: run a case with a fluid solver.
//!
//! Filled in by the coupling driver; until a fluid solver exists it says so and exits 2.

use std::path::PathBuf;

/// Arguments of `capsule run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The case file (TOML).
    pub case: PathBuf,
    /// Which fluid solver: `rust` (in-process FEM) or `fenicsx` (ZeroMQ server).
    #[arg(long, default_value = "rust")]
    pub fluid: String,
    /// Run directory (default: the case's `output.dir`, else `results/<case name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn execute(args: &RunArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "{}: no fluid solver is available yet (the `{}` fluid is not built); \
         `capsule check` and `capsule mesh` work",
        args.case.display(),
        args.fluid
    )
}
