//! `capsule converge CASE [--levels N] [--ratio R] [--refine both|nx|ny] [--dt-levels M]
//! [--jitter K] [--out DIR]`: the case on
//! a refinement ladder, with every reported scalar's observed order, Richardson extrapolate
//! and GCI uncertainty (`capsule::converge`), printed and written to `DIR/convergence.json`.

use super::run::ServerArgs;
use anyhow::Context;
use capsule::converge::{converge, Ladder, Refine};
use capsule::fluids::{FluidChoice, FluidKind};
use capsule_case::case::Case;
use std::path::PathBuf;

/// Arguments of `capsule converge`.
#[derive(Debug, clap::Args)]
pub struct ConvergeArgs {
    /// The case file (TOML): the coarsest level of the mesh ladder.
    pub case: PathBuf,
    /// Mesh levels, the case being the first (3 give an observed order).
    #[arg(long, default_value_t = 3)]
    pub levels: usize,
    /// Refinement ratio from one level to the next (cells per direction, membrane
    /// segments, and dt for the dt ladder).
    #[arg(long, default_value_t = 2.0)]
    pub ratio: f64,
    /// The mesh directions the mesh ladder refines: both, or one (the other keeps the case's
    /// cells; the membrane points are refined in every case).
    #[arg(long, value_enum, default_value_t = Refine::Both)]
    pub refine: Refine,
    /// dt levels on the case's mesh (0: no dt ladder; 3 give an order).
    #[arg(long, default_value_t = 0)]
    pub dt_levels: usize,
    /// Neighbouring meshes of the case, ny + 1 … ny + N cells (nx and the membrane
    /// segments scaled alike), for the grid-position spread of every scalar (0: none; up to 8).
    #[arg(long, default_value_t = 0)]
    pub jitter: usize,
    /// Which fluid solver runs the levels.
    #[arg(long, value_enum, default_value_t = FluidKind::Rust)]
    pub fluid: FluidKind,
    #[command(flatten)]
    pub server: ServerArgs,
    /// Directory of the levels and of convergence.json (default `results/<case>_converge`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
}

pub fn execute(args: &ConvergeArgs) -> anyhow::Result<()> {
    let case = Case::from_file(&args.case)?;
    let choice = FluidChoice {
        kind: args.fluid,
        fenicsx: args.server.choice()?,
        record: None,
    };
    let ladder = Ladder {
        levels: args.levels,
        dt_levels: args.dt_levels,
        ratio: args.ratio,
        refine: args.refine,
        jitter: args.jitter,
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}_converge", case.name)));
    capsule::run::interrupt::install();
    let report = converge(&case, &ladder, &choice, &out, !args.quiet)
        .with_context(|| format!("capsule converge {}", args.case.display()))?;
    let json = out.join("convergence.json");
    let text = serde_json::to_string_pretty(&report)? + "\n";
    std::fs::write(&json, text).with_context(|| format!("writing {}", json.display()))?;
    super::print(&(report.table() + &format!("written to {}\n", json.display())))
}
