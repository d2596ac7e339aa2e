//! `capsule run CASE [--fluid rust|fenicsx] [--out DIR] [--quiet] [--force]`: run a case with
//! a fluid solver (`capsule_membrane::run::run_case`) into its run directory.
//!
//! - `--fluid rust`: the in-process FEM solver (`fluid::rust_fem::RustFem`).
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
use capsule_case::case::Case;
use capsule_membrane::fluid::rust_fem::RustFem;
use capsule_membrane::fluid::server_process::FenicsxServer;
use capsule_membrane::fluid::zmq_client::{ClientOptions, Pid, Recording, ZmqFluid};
use capsule_membrane::fluid::FluidSolver;
use capsule_membrane::run::checkpoint::case_hash;
use capsule_membrane::run::{
    inspect_run_dir, prepare_run_dir, run_case_with, PreviousRun, RunOptions, Summary,
};
use std::path::{Path, PathBuf};
use std::time::Duration;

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
    /// No progress line on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Overwrite a finished run in the run directory.
    #[arg(long)]
    pub force: bool,
    /// ZeroMQ endpoint of the FEniCSx fluid server (`--fluid fenicsx`).
    #[arg(long)]
    pub endpoint: Option<String>,
    /// Mesh directory the server reads (`capsule mesh CASE -o DIR`); default `OUT/mesh`.
    #[arg(long)]
    pub mesh_dir: Option<PathBuf>,
    /// MPI ranks of the FEniCSx server that `capsule` starts itself (no `--endpoint`).
    #[arg(long, default_value_t = 1)]
    pub np: usize,
    /// Pid of the fluid server, to notice at once when it dies.
    #[arg(long)]
    pub fluid_pid: Option<u32>,
    /// The fluid server's log, named in error messages.
    #[arg(long)]
    pub fluid_log: Option<PathBuf>,
    /// Longest wait for one reply of the fluid server, in seconds.
    #[arg(long, default_value_t = 600.0)]
    pub fluid_timeout: f64,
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FluidKind {
    Rust,
    Fenicsx,
}

fn fluid_kind(name: &str) -> anyhow::Result<FluidKind> {
    match name {
        "rust" => Ok(FluidKind::Rust),
        "fenicsx" => Ok(FluidKind::Fenicsx),
        other => anyhow::bail!("--fluid {other:?}: expected \"rust\" or \"fenicsx\""),
    }
}

pub fn execute(args: &RunArgs) -> anyhow::Result<()> {
    let kind = fluid_kind(&args.fluid)?;
    if !(args.fluid_timeout > 0.0 && args.fluid_timeout.is_finite()) {
        anyhow::bail!(
            "--fluid-timeout {}: expected a positive number of seconds",
            args.fluid_timeout
        );
    }
    let case = Case::from_file(&args.case)?;
    capsule_membrane::run::interrupt::install();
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
    let summary = match kind {
        FluidKind::Rust => {
            let fluid = RustFem::new(&case)
                .map_err(anyhow::Error::from)
                .with_context(|| format!("{}: building the rust fluid", args.case.display()))?;
            match &args.record {
                Some(path) => {
                    let mut fluid = Recording::create(fluid, path, &args.case)
                        .map_err(anyhow::Error::from)
                        .with_context(|| format!("--record {}", path.display()))?;
                    run(&case, &mut fluid, &dir, args.force, &options)?
                }
                None => run(&case, &mut { fluid }, &dir, args.force, &options)?,
            }
        }
        FluidKind::Fenicsx => {
            let mesh_dir = args.mesh_dir.clone().unwrap_or_else(|| dir.join("mesh"));
            // Without an endpoint, start (and own) the server; it stops when `server` drops.
            let server = match &args.endpoint {
                Some(_) => None,
                None => {
                    if !mesh_dir.join("mesh.msh").exists() {
                        std::fs::create_dir_all(&mesh_dir)
                            .with_context(|| format!("creating {}", mesh_dir.display()))?;
                        case.quad_mesh().write_msh(&mesh_dir.join("mesh.msh"))?;
                    }
                    std::fs::create_dir_all(&dir)
                        .with_context(|| format!("creating {}", dir.display()))?;
                    let log = args
                        .fluid_log
                        .clone()
                        .unwrap_or_else(|| dir.join("fluid.log"));
                    let server = FenicsxServer::spawn(&args.case, &mesh_dir, &log, args.np)
                        .map_err(anyhow::Error::from)
                        .with_context(|| {
                            format!("starting the FEniCSx server (its log: {})", log.display())
                        })?;
                    Some((server, log))
                }
            };
            let endpoint = match (&args.endpoint, &server) {
                (Some(endpoint), _) => endpoint.clone(),
                (None, Some((server, _))) => server.endpoint().to_string(),
                (None, None) => unreachable!("a server is started when no endpoint is given"),
            };
            let endpoint = endpoint.as_str();
            let liveness = match (&args.fluid_pid, &server) {
                (Some(pid), _) => Some(Pid(*pid)),
                (None, Some((server, _))) => Some(server.liveness()),
                (None, None) => None,
            };
            let client = ClientOptions {
                timeout: Duration::from_secs_f64(args.fluid_timeout),
                liveness: liveness.map(|p| Box::new(p) as _),
                record: args.record.clone(),
            };
            let log = args
                .fluid_log
                .clone()
                .or(server.as_ref().map(|(_, log)| log.clone()));
            let context = fenicsx_context(endpoint, log.as_deref());
            let mut fluid = ZmqFluid::connect_with(endpoint, &args.case, &mesh_dir, client)
                .map_err(anyhow::Error::from)
                .with_context(|| context.clone())?;
            let summary = run(&case, &mut fluid, &dir, args.force, &options)
                .with_context(|| context.clone())?;
            fluid.shutdown().context("shutting the fluid server down")?;
            summary
        }
    };
    report(&summary, &dir)
}

fn fenicsx_context(endpoint: &str, log: Option<&Path>) -> String {
    match log {
        Some(log) => format!("FEniCSx fluid at {endpoint} (its log: {})", log.display()),
        None => format!("FEniCSx fluid at {endpoint}"),
    }
}

/// Clean the run directory (saying what was replaced; not for a restart) and run the case.
pub(crate) fn run(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    dir: &Path,
    force: bool,
    options: &RunOptions,
) -> anyhow::Result<Summary> {
    if options.restart {
        return run_case_with(case, fluid, dir, options)
            .with_context(|| format!("restart of {} in {}", case.source.display(), dir.display()));
    }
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
    run_case_with(case, fluid, dir, options).with_context(|| {
        format!(
            "run of {} stopped; what was written is in {} (summary.json: complete: false)",
            case.source.display(),
            dir.display()
        )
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_fluid_is_refused_by_name() {
        let err = fluid_kind("openfoam").unwrap_err().to_string();
        assert!(err.contains("openfoam") && err.contains("rust") && err.contains("fenicsx"));
        assert_eq!(fluid_kind("rust").unwrap(), FluidKind::Rust);
        assert_eq!(fluid_kind("fenicsx").unwrap(), FluidKind::Fenicsx);
    }
}
