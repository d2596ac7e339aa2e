//! `capsule run CASE [--fluid rust|fenicsx|sharp] [--out DIR] [--quiet] [--force]`: run a case with
//! a fluid solver (`capsule::run::run_case`) into its run directory.
//!
//! - `--fluid rust`: the in-process FEM solver (`fluid::rust_fem::RustFem`).
//! - `--fluid sharp`: the sharp-interface reference (`fluids::sharp::SharpStokes`), for
//!   quasi-steady Stokes cases; it refuses other cases before any step, naming the key.
//! - `--fluid fenicsx`: the FEniCSx server over ZeroMQ at `--endpoint` (the `launch` script
//!   starts it and passes `--endpoint`, `--fluid-pid`, `--fluid-log`; the mesh the server
//!   reads is `--mesh-dir`, by default `OUT/mesh`, where `launch` writes it). Without
//!   `--endpoint`, `capsule` starts the server itself (`fluid::server_process`, under
//!   `mpirun -n K` with `--np K`), writes the mesh if it is missing, logs the server to
//!   `--fluid-log` (default `OUT/fluid.log`) and tears it down when the run ends.
//!
//! - `--restart RUN_DIR`: continue the run in RUN_DIR from its last checkpoint
//!   (`run::checkpoint`); a checkpoint of another case (hash of the case text) or fluid, or
//!   none at all, is an error (exit 2).
//! - `--record FILE`: every exchange with the fluid to FILE (`capsule replay FILE`); the
//!   Rust fluid is wrapped in `zmq_client::Recording` for this.
//!
//! A directory holding a finished run is refused unless `--force`; an unfinished one is
//! replaced (both say so on stderr). Errors exit 2 via `main`, after `summary.json` has been
//! written with `complete: false` and the message.

use anyhow::Context;
use capsule::fluids::{FenicsxChoice, Fluid, FluidChoice, FluidKind};
use capsule::run::checkpoint::case_hash;
use capsule::run::{
    inspect_run_dir, prepare_run_dir, run_case_with, PreviousRun, RunOptions, Summary,
};
use capsule_case::case::Case;
use capsule_coupling::fluid::FluidSolver;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Arguments of `capsule run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The case file (TOML).
    pub case: PathBuf,
    /// Which fluid solver: `rust` (in-process FEM) or `fenicsx` (ZeroMQ server).
    #[arg(long, value_enum, default_value_t = FluidKind::Rust)]
    pub fluid: FluidKind,
    /// Run directory (default: the case's `output.dir`, else `results/<case name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress line on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Overwrite a finished run in the run directory.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub server: ServerArgs,
    /// Record every exchange with the fluid (the server's messages, or the Rust fluid's
    /// calls in the same format) to this file, for `capsule replay FILE`.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Continue the run in RUN_DIR from its last checkpoint (`output.checkpoint_every`).
    #[arg(long, value_name = "RUN_DIR")]
    pub restart: Option<PathBuf>,
    /// Stop after this many accepted steps, as if killed (tests of --restart).
    #[arg(long, hide = true)]
    pub stop_after: Option<usize>,
}

/// How to reach or start the FEniCSx server (`--fluid fenicsx`); shared with `cross-check`.
#[derive(Debug, clap::Args)]
pub struct ServerArgs {
    /// ZeroMQ endpoint of a FEniCSx fluid server someone else started (default: `capsule`
    /// starts its own on a private ipc endpoint and stops it at the end).
    #[arg(long)]
    pub endpoint: Option<String>,
    /// Mesh directory the server reads (default `OUT/mesh`, written from the case); a given
    /// one is checked against the case.
    #[arg(long)]
    pub mesh_dir: Option<PathBuf>,
    /// MPI ranks of the FEniCSx server that `capsule` starts itself.
    #[arg(long, default_value_t = 1)]
    pub np: usize,
    /// Pid of a fluid server started by someone else, to notice at once when it dies.
    #[arg(long)]
    pub fluid_pid: Option<u32>,
    /// The fluid server's log (default `OUT/fluid.log` for a server `capsule` starts).
    #[arg(long)]
    pub fluid_log: Option<PathBuf>,
    /// Longest wait for one reply of the fluid server, in seconds.
    #[arg(long, default_value_t = 600.0)]
    pub fluid_timeout: f64,
}

impl ServerArgs {
    /// The validated choice.
    pub fn choice(&self) -> anyhow::Result<FenicsxChoice> {
        if !(self.fluid_timeout > 0.0 && self.fluid_timeout.is_finite()) {
            anyhow::bail!(
                "--fluid-timeout {}: expected a positive number of seconds",
                self.fluid_timeout
            );
        }
        if self.np == 0 {
            anyhow::bail!("--np 0: expected at least 1 process");
        }
        Ok(FenicsxChoice {
            endpoint: self.endpoint.clone(),
            mesh_dir: self.mesh_dir.clone(),
            np: self.np,
            pid: self.fluid_pid,
            log: self.fluid_log.clone(),
            timeout: Duration::from_secs_f64(self.fluid_timeout),
            append_log: false,
        })
    }
}

pub fn execute(args: &RunArgs) -> anyhow::Result<()> {
    let mut choice = FluidChoice {
        kind: args.fluid,
        fenicsx: args.server.choice()?,
        record: args.record.clone(),
    };
    // A restart continues a run: its server log too (a refused restart must not erase it).
    choice.fenicsx.append_log = args.restart.is_some();
    let case = Case::from_file(&args.case)?;
    capsule::run::interrupt::install();
    let text = std::fs::read_to_string(&args.case)
        .with_context(|| format!("{}: reading the case", args.case.display()))?;
    let dir = match (&args.restart, &args.out) {
        (Some(run_dir), Some(out)) if run_dir != out => anyhow::bail!(
            "--restart {} and --out {}: a restart continues in its own run directory",
            run_dir.display(),
            out.display()
        ),
        (Some(run_dir), _) => run_dir.clone(),
        (None, out) => out.clone().unwrap_or_else(|| case.output.dir.clone()),
    };
    if args.restart.is_some() && args.record.is_some() {
        anyhow::bail!(
            "--record with --restart: a recording replays a whole run from t = 0 \
             (record the original run instead)"
        );
    }
    let options = RunOptions {
        progress: !args.quiet,
        restart: args.restart.is_some(),
        stop_after: args.stop_after,
        case_hash: case_hash(&text),
    };
    // Refuse a finished run before any set-up; clean the directory only once the fluid is up.
    // A restart keeps the directory (its checkpoint is checked when the run starts).
    if !options.restart {
        inspect_run_dir(&dir, args.force)?;
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    if !options.restart {
        // The previous run's records go before the fluid is set up: a set-up that fails then
        // leaves a summary of this run, not the replaced one's.
        replace_previous(&dir, args.force)?;
    }
    let mut fluid = match Fluid::open(&case, &dir, &choice) {
        Ok(fluid) => fluid,
        Err(e) => {
            if !options.restart {
                let mut summary = Summary::new(&case, choice.kind.name().to_string());
                summary.error = Some(format!("setting up the fluid: {e}"));
                let _ = summary.write(&dir);
            }
            return Err(e.into());
        }
    };
    let description = fluid.description().to_string();
    let summary =
        run_prepared(&case, fluid.solver(), &dir, &options).with_context(|| description.clone())?;
    fluid
        .close()
        .map_err(anyhow::Error::from)
        .with_context(|| format!("closing {description}"))?;
    report(&summary, &dir)
}

/// Clean the run directory (saying what was replaced; not for a restart) and run the case.
pub(crate) fn run(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    dir: &Path,
    force: bool,
    options: &RunOptions,
) -> anyhow::Result<Summary> {
    if !options.restart {
        replace_previous(dir, force)?;
    }
    run_prepared(case, fluid, dir, options)
}

/// Remove the records of a previous run in `dir` (`prepare_run_dir`), saying so.
fn replace_previous(dir: &Path, force: bool) -> anyhow::Result<()> {
    match prepare_run_dir(dir, force)? {
        PreviousRun::None => {}
        PreviousRun::Incomplete => eprintln!(
            "capsule run: {} held an unfinished run; it is replaced",
            dir.display()
        ),
        PreviousRun::Forced => eprintln!(
            "capsule run: --force: the previous run in {} is replaced",
            dir.display()
        ),
    }
    Ok(())
}

/// Run the case in its prepared directory; a failure says what the directory holds.
fn run_prepared(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    dir: &Path,
    options: &RunOptions,
) -> anyhow::Result<Summary> {
    let what = if options.restart { "restart" } else { "run" };
    run_case_with(case, fluid, dir, options).with_context(|| {
        let records = match Summary::read(dir) {
            Ok(Some(s)) if !s.complete => {
                format!(
                    "what was written is in {} (summary.json: complete: false)",
                    dir.display()
                )
            }
            _ => format!("no summary could be written to {}", dir.display()),
        };
        format!("{what} of {} stopped; {records}", case.source.display())
    })
}

pub(crate) fn report(summary: &Summary, dir: &Path) -> anyhow::Result<()> {
    let num = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |v| format!("{v:.6} {unit}"));
    let stopped = match (&summary.error, summary.complete) {
        (Some(why), false) => format!("  not finished: {why}\n"),
        _ => String::new(),
    };
    let mut text = stopped
        + &format!(
            "{}: {} steps ({} rejected), {:.2} coupling iterations per step, {:.1} s\n",
            summary.case,
            summary.steps,
            summary.rejected_steps,
            summary.mean_coupling_iterations.unwrap_or(0.0),
            summary.wall_time_s
        );
    text += &format!(
        "  single-phase ΔP {}, peak ΔP {} at t = {}, blocking factor {}\n",
        num(summary.single_phase_pressure_pa, "Pa"),
        num(summary.peak_pressure_pa, "Pa"),
        num(summary.peak_time_s, "s"),
        summary
            .blocking_factor
            .map_or("-".into(), |f| format!("{f:.4}"))
    );
    if summary.peak_after_retry {
        text += "  the peak is at a retried (halved) step or the step after one: it may be the \
                 transient of the step change; check it against timeseries.csv\n";
    }
    text += &format!(
        "  area drift {:+.3e} (max {:.3e}); results in {}\n",
        summary.area_drift.last,
        summary.area_drift.max_abs,
        dir.display()
    );
    super::print(&text)
}
