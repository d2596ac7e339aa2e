//! `capsule run`: the time loop of a case, its output files and its summary.
//!
//! A single-phase case (no `[capsule]`) is one steady solve: the summary holds
//! `single_phase_pressure_pa`. A capsule case:
//!
//! 1. the steady single-phase inlet pressure `ΔP_single` (for the blocking factor);
//! 2. from rest, the start-up probe (`run::startup`) that fixes the time after which the
//!    peak is searched;
//! 3. `fluid.initialise()`, the pre-inflated capsules of the case (`MembraneSet::from_case`:
//!    half rings in the half channel, closed rings in the full one),
//!    and the time loop to `time.end`: each step is one [`Coupler::advance`] (strong
//!    coupling, docs/PHYSICS.md §8), then the optional area correction, then the outputs.
//!
//! **Step sizes.** Steps aim at the grid `tₙ = n·dt` (and `time.end`). A step that the
//! coupler had to halve ends off the grid; the next step then aims at the next grid point
//! (another dt/2), and the run continues with the case's dt. Rejected attempts are counted in
//! `rejected_steps` and listed in `coupling_log.csv`.
//!
//! Output (docs/ARCHITECTURE.md, "Run directory"): `timeseries.csv` (row 0 is the initial
//! state: pressure 0 from rest — the paper's zero initial pressure — or `ΔP_single` for a
//! steady start), `membrane/` snapshots every `output.snapshots_every` steps and at the
//! initial and final states, `fields/` via `FluidSolver::write_fields` every
//! `output.fields_every` steps and at the end (the trait's `dir` is the run directory; the
//! fluid writes into its `fields/`), `coupling_log.csv`, `summary.json`.

pub mod capsules;
pub mod checkpoint;
mod error;
pub mod interrupt;
pub mod output;
mod run_dir;
pub mod startup;
pub mod summary;

use capsule_case::case::{Case, InitialFlow, KinkCorrection};
use capsule_coupling::fluid::{FluidError, FluidSolver};
use capsule_coupling::{kink, Coupler};
use capsule_membrane::MembraneSet;
use nalgebra::Vector2;
use output::{io_error, CsvWriter, TimeseriesRow, COUPLING_LOG_HEADER, TIMESERIES_HEADER};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use error::{error_chain, RunError};
pub use run_dir::{inspect_run_dir, prepare_run_dir, PreviousRun};
pub use summary::Summary;

/// How a run is started and when it stops.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// A status line on stderr.
    pub progress: bool,
    /// Continue from the last checkpoint in the run directory instead of starting at t = 0.
    pub restart: bool,
    /// Stop (summary `complete: false`) once this many steps are accepted, as a run killed
    /// right after that step's outputs would (tests of the restart; hidden CLI flag).
    pub stop_after: Option<usize>,
    /// `checkpoint::case_hash` of the case file's text, stored in checkpoints.
    pub case_hash: String,
}

impl RunOptions {
    /// Options of a fresh run; the case hash is that of the file `case.source` (or, if it
    /// cannot be read, of the resolved case as JSON).
    pub fn new(case: &Case, progress: bool) -> Self {
        let text = std::fs::read_to_string(&case.source)
            .unwrap_or_else(|_| serde_json::to_string(case).unwrap_or_default());
        RunOptions {
            progress,
            restart: false,
            stop_after: None,
            case_hash: checkpoint::case_hash(&text),
        }
    }
}

/// Run `case` with `fluid`, writing into `out_dir` (created if needed; see
/// [`prepare_run_dir`] for what to do with an old one first). `progress` prints a status line
/// on stderr. On an error the summary is written with `complete: false` and the message.
pub fn run_case(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    out_dir: &Path,
    progress: bool,
) -> Result<Summary, RunError> {
    run_case_with(case, fluid, out_dir, &RunOptions::new(case, progress))
}

/// How the time loop ended.
enum Ending {
    Complete,
    Stopped(usize),
}

/// [`run_case`] with a restart from the run directory's checkpoint and/or a stop.
pub fn run_case_with(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    out_dir: &Path,
    options: &RunOptions,
) -> Result<Summary, RunError> {
    let clock = Instant::now();
    let resume = if options.restart {
        Some(checked_checkpoint(case, fluid, out_dir, options)?)
    } else {
        None
    };
    for d in [
        out_dir.to_path_buf(),
        out_dir.join("membrane"),
        out_dir.join("fields"),
    ] {
        std::fs::create_dir_all(&d).map_err(io_error(&d))?;
    }
    let mut summary = match &resume {
        Some((ck, _)) => Summary {
            complete: false,
            error: None,
            error_kind: None,
            error_attempts: None,
            error_point_m: None,
            ..ck.summary.clone()
        },
        None => Summary::new(case, fluid.name()),
    };
    let wall_before = summary.wall_time_s;
    summary.write(out_dir)?;
    let timing = Timing { clock, wall_before };
    let result = time_loop(case, fluid, out_dir, options, &mut summary, timing, resume);
    if options.progress {
        eprintln!();
    }
    summary.wall_time_s = timing.wall();
    match result {
        Ok(Ending::Complete) => {
            summary.complete = true;
            summary.write(out_dir)?;
            Ok(summary)
        }
        Ok(Ending::Stopped(step)) => {
            summary.record_stop(format!("stopped after step {step} (--stop-after)"));
            summary.write(out_dir)?;
            Ok(summary)
        }
        Err(e) => {
            summary.record_error(&e);
            // The run's own error matters more than a failure to record it.
            let _ = summary.write(out_dir);
            Err(e)
        }
    }
}

/// The last checkpoint of `out_dir`, refused if it belongs to another case or fluid.
fn checked_checkpoint(
    case: &Case,
    fluid: &dyn FluidSolver,
    out_dir: &Path,
    options: &RunOptions,
) -> Result<(checkpoint::RunCheckpoint, PathBuf), RunError> {
    let (ck, dir) = checkpoint::read(out_dir)?;
    let mismatch = |what: String| RunError::CheckpointMismatch {
        dir: dir.clone(),
        what,
    };
    if ck.case_hash != options.case_hash || ck.case != case.name {
        return Err(mismatch(format!(
            "another case: it was written by a run of case `{}` (case text hash {}), this \
             is `{}` from {} (hash {})",
            ck.case,
            ck.case_hash,
            case.name,
            case.source.display(),
            options.case_hash
        )));
    }
    if ck.fluid != fluid.name() {
        return Err(mismatch(format!(
            "another fluid: it was written with `{}`, this run uses `{}`",
            ck.fluid,
            fluid.name()
        )));
    }
    let finished = Summary::read(out_dir)
        .ok()
        .flatten()
        .is_some_and(|s| s.complete);
    if finished {
        return Err(mismatch(format!(
            "a finished run ({} says complete: true): nothing to restart",
            out_dir.join("summary.json").display()
        )));
    }
    Ok((ck, dir))
}

/// Wall time of the run, a restarted one's earlier part included.
#[derive(Clone, Copy)]
struct Timing {
    clock: Instant,
    wall_before: f64,
}

impl Timing {
    fn wall(&self) -> f64 {
        self.wall_before + self.clock.elapsed().as_secs_f64()
    }
}

fn fluid_error(context: &str) -> impl FnOnce(FluidError) -> RunError + '_ {
    move |source| RunError::Fluid {
        context: context.to_string(),
        source,
    }
}

/// The time loop's state between steps.
struct LoopState {
    membrane: MembraneSet,
    x: Vec<Vector2<f64>>,
    area0: f64,
    t: f64,
    step: usize,
    last_snapshot: usize,
    last_fields: usize,
    coupler: Coupler,
    series: CsvWriter,
    log: CsvWriter,
}

/// The row of a state; the global columns are of all the capsules together (with one, its
/// own: the same numbers as before there were several).
fn series_row(
    case: &Case,
    membrane: &MembraneSet,
    x: &[Vector2<f64>],
    (step, t, dt, p): (usize, f64, f64, f64),
    iterations: usize,
    residual: f64,
    step_wall: f64,
) -> TimeseriesRow {
    let rows = capsules::measure(membrane, x);
    let all = capsules::Totals::of(&rows);
    TimeseriesRow {
        step,
        t,
        dt,
        inlet_pressure: p,
        area: all.area,
        perimeter: all.perimeter,
        front_x: all.front_x,
        rear_x: all.rear_x,
        max_tension: all.max_tension,
        coupling_iterations: iterations,
        residual,
        step_wall,
        capsules: rows,
        per_capsule: capsules::per_capsule_columns(case),
    }
}

/// A fresh run: the single-phase pressure, the start-up probe, the initial state and its
/// outputs. `None` for a single-phase case (no capsule: nothing to march).
fn start_fresh(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    out_dir: &Path,
    summary: &mut Summary,
) -> Result<Option<LoopState>, RunError> {
    let single = fluid
        .single_phase_pressure()
        .map_err(fluid_error("steady single-phase solve"))?;
    summary.single_phase_pressure_pa = Some(single);
    summary.write(out_dir)?;
    if case.capsules.is_empty() {
        summary.startup_rule = "single-phase case: one steady solve".into();
        return Ok(None);
    };
    let (dt, end) = (case.time.dt, case.time.end);

    match case.flow.initial {
        InitialFlow::Steady => {
            summary.startup_excluded_until_s = Some(0.0);
            summary.startup_rule = "flow.initial = steady: no start-up, nothing excluded".into();
        }
        InitialFlow::Rest => {
            let probe = startup::probe_startup(fluid, dt, end, single)
                .map_err(fluid_error("single-phase start-up probe"))?;
            summary.startup_probe_solves = probe.solves;
            summary.startup_excluded_until_s = probe.settled_at;
            summary.startup_rule = format!(
                "first t from which the single-phase flow started from rest with the same dt \
                 stays within {} % of the steady single-phase pressure{}",
                100.0 * startup::STARTUP_TOLERANCE,
                if probe.settled_at.is_none() {
                    "; it never settled before time.end, so no peak is reported"
                } else {
                    ""
                }
            );
        }
    }
    fluid
        .initialise()
        .map_err(fluid_error("initialising the fluid"))?;

    let (membrane, x) = MembraneSet::from_case(case);
    let first = series_row(case, &membrane, &x, (0, 0.0, 0.0, 0.0), 0, 0.0, 0.0);
    let area0 = first.area;
    summary.capsules = capsules::CapsuleSummary::initial(&first.capsules);
    let header = if capsules::per_capsule_columns(case) {
        format!(
            "{TIMESERIES_HEADER}{}",
            capsules::header(case.capsules.len())
        )
    } else {
        TIMESERIES_HEADER.to_string()
    };
    let mut series = CsvWriter::create(&out_dir.join("timeseries.csv"), &header)?;
    let log = CsvWriter::create(&out_dir.join("coupling_log.csv"), COUPLING_LOG_HEADER)?;
    let p0 = match case.flow.initial {
        InitialFlow::Rest => 0.0,
        InitialFlow::Steady => single,
    };
    series.row(&series_row(case, &membrane, &x, (0, 0.0, 0.0, p0), 0, 0.0, 0.0).csv())?;
    output::write_snapshot(&out_dir.join("membrane"), 0, 0.0, &membrane, &x)?;
    if case.output.fields_every > 0 || case.output.fields_at.first() == Some(&0.0) {
        fluid
            .write_fields(out_dir, 0, 0.0)
            .map_err(fluid_error("writing the initial fields"))?;
    }
    Ok(Some(LoopState {
        coupler: coupler(case, &membrane),
        membrane,
        x,
        area0,
        t: 0.0,
        step: 0,
        last_snapshot: 0,
        last_fields: 0,
        series,
        log,
    }))
}

/// The case's coupling of `membrane` to the fluid: its scheme, the domain its positions are
/// checked against, the kinematic time scheme and the kink correction.
fn coupler(case: &Case, membrane: &MembraneSet) -> Coupler {
    Coupler::new(case.coupling)
        .with_domain(case.quad_mesh())
        .with_time_scheme(case.fluid.time_scheme)
        .with_kink_correction(kink_correction(case, membrane))
}

/// The case's kink correction of the membrane velocity for `membrane`'s rings
/// (`coupling.kink_correction = "local"`), or `None`.
pub fn kink_correction(case: &Case, membrane: &MembraneSet) -> Option<kink::KinkCorrection> {
    (case.coupling.kink_correction == KinkCorrection::Local).then(|| {
        let rings = membrane
            .ranges()
            .into_iter()
            .map(|r| (r, membrane.kind()))
            .collect();
        kink::KinkCorrection::new(
            &case.quad_mesh(),
            case.fluid.viscosity,
            case.coupling.stream_spline,
            rings,
        )
    })
}

/// A restarted run: the loop's state and the fluid's from the checkpoint; the output files
/// cut back to the checkpoint's step.
fn resume(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    out_dir: &Path,
    (ck, dir): (checkpoint::RunCheckpoint, PathBuf),
) -> Result<LoopState, RunError> {
    let bad = |reason: String| RunError::BadCheckpoint {
        path: dir.join(checkpoint::STATE_FILE),
        reason,
    };
    if case.capsules.is_empty() {
        return Err(bad("the case has no capsule".into()));
    }
    let membrane = MembraneSet::with_rest_lengths(case, &ck.rest_lengths_m).map_err(bad)?;
    if membrane.points() != ck.positions_m.len() {
        return Err(bad(format!(
            "{} positions for {} rest lengths",
            ck.positions_m.len(),
            ck.rest_lengths_m.len()
        )));
    }
    let mut coupler = coupler(case, &membrane);
    coupler.restore(&ck.coupler).map_err(bad)?;
    fluid
        .initialise()
        .map_err(fluid_error("initialising the fluid before the restore"))?;
    fluid
        .restore(&dir.join(checkpoint::FLUID_DIR))
        .map_err(fluid_error("restoring the fluid's checkpoint"))?;

    let (series_path, log_path) = (
        out_dir.join("timeseries.csv"),
        out_dir.join("coupling_log.csv"),
    );
    checkpoint::truncate_csv(&series_path, ck.step)?;
    checkpoint::truncate_csv(&log_path, ck.step)?;
    checkpoint::remove_files_after(&out_dir.join("membrane"), "membrane_", ck.step)?;
    checkpoint::remove_files_after(&out_dir.join("fields"), "fluid_", ck.step)?;
    Ok(LoopState {
        membrane,
        x: ck
            .positions_m
            .iter()
            .map(|p| Vector2::new(p[0], p[1]))
            .collect(),
        area0: ck.area0_m2,
        t: ck.t_s,
        step: ck.step,
        last_snapshot: ck.last_snapshot,
        last_fields: ck.last_fields,
        coupler,
        series: CsvWriter::append(&series_path)?,
        log: CsvWriter::append(&log_path)?,
    })
}

fn time_loop(
    case: &Case,
    fluid: &mut dyn FluidSolver,
    out_dir: &Path,
    options: &RunOptions,
    summary: &mut Summary,
    timing: Timing,
    restart: Option<(checkpoint::RunCheckpoint, PathBuf)>,
) -> Result<Ending, RunError> {
    let state = match restart {
        Some(ck) => resume(case, fluid, out_dir, ck)?,
        None => match start_fresh(case, fluid, out_dir, summary)? {
            Some(state) => state,
            None => return Ok(Ending::Complete),
        },
    };
    let LoopState {
        membrane,
        mut x,
        area0,
        mut t,
        mut step,
        mut last_snapshot,
        mut last_fields,
        mut coupler,
        mut series,
        mut log,
    } = state;
    let throats = case.channel.throats();
    capsules::complete_summaries(summary, &membrane, &x, area0).map_err(|reason| {
        RunError::BadCheckpoint {
            path: out_dir.join(checkpoint::CHECKPOINT_DIR),
            reason,
        }
    })?;
    let (dt, end) = (case.time.dt, case.time.end);
    let snapshots = out_dir.join("membrane");
    let mut last_print = Instant::now();
    let (loop_start, t_start) = (Instant::now(), t);
    let total_steps = (end / dt).ceil() as usize;
    let mut previous_short = false; // the last step was shorter than dt (a retry's)
    while t < end - 1e-9 * dt {
        if interrupt::requested() {
            return Err(RunError::Interrupted { step: step + 1, t });
        }
        if options.stop_after.is_some_and(|s| step >= s) {
            return Ok(Ending::Stopped(step));
        }
        let dt_step = next_step_size(t, dt, end);
        let step_clock = Instant::now();
        let report = coupler.advance(fluid, &membrane, &x, dt_step, step + 1, t)?;
        let step_wall = step_clock.elapsed().as_secs_f64();
        step += 1;
        for (attempt, failed) in report.rejected.iter().enumerate() {
            for (k, r) in failed.history.iter().enumerate() {
                log.row(&format!(
                    "{step},{t:e},{:e},{attempt},0,{},{r:e}",
                    failed.dt,
                    k + 1
                ))?;
            }
            if options.progress {
                eprintln!(
                    "\nstep {step} (t = {t:.6} s): dt = {:.3e} s rejected ({}), retrying with dt/2",
                    failed.dt, failed.failure
                );
            }
        }
        let attempt = report.rejected.len();
        for (k, r) in report.outcome.history.iter().enumerate() {
            log.row(&format!(
                "{step},{t:e},{:e},{attempt},1,{},{r:e}",
                report.dt,
                k + 1
            ))?;
        }
        let solves: usize = report.rejected.iter().map(|f| f.history.len()).sum();
        summary.fluid_solves += solves + report.outcome.iterations;
        summary.rejected_steps += report.rejected.len();
        t = snap_to_grid(t + report.dt, dt, end);
        x = report.outcome.positions;
        capsules::after_step(case, &membrane, &mut x, &summary.capsules, step, t)?;
        let p = report.outcome.inlet_pressure;
        let (iterations, residual) = (report.outcome.iterations, report.outcome.residual);
        let r = series_row(
            case,
            &membrane,
            &x,
            (step, t, report.dt, p),
            iterations,
            residual,
            step_wall,
        );
        series.row(&r.csv())?;
        summary.record_step(iterations, t);
        let short = report.dt < dt_step * (1.0 - 1e-9) || !report.rejected.is_empty();
        summary.record_pressure(t, p, short || previous_short);
        previous_short = short;
        summary.area_drift.record(r.area, area0);
        let curvature = membrane
            .rings
            .iter()
            .zip(membrane.split(&x))
            .map(|(ring, xr)| ring.max_curvature(xr))
            .fold(0.0, f64::max);
        summary.record_curvature(t, curvature);
        let counted = summary.startup_excluded_until_s.is_some_and(|t0| t >= t0);
        for (s, row) in summary.capsules.iter_mut().zip(&r.capsules) {
            s.record(row, &throats, t, p, counted);
        }

        let front = r.front_x;
        let outlet_margin = case.channel.length / case.mesh.nx as f64;
        let leaving = front >= case.channel.length - outlet_margin;
        let every = |n: usize| n > 0 && step % n == 0;
        // `output.fields_at`: the first step at or after each listed time (after t − dt).
        let wanted = case
            .output
            .fields_at
            .iter()
            .any(|&at| at > t - report.dt + 1e-9 * dt && at <= t + 1e-9 * dt);
        if every(case.output.snapshots_every) || wanted {
            output::write_snapshot(&snapshots, step, t, &membrane, &x)?;
            last_snapshot = step;
        }
        if every(case.output.fields_every) || wanted {
            fluid
                .write_fields(out_dir, step, t)
                .map_err(fluid_error("writing the fields"))?;
            last_fields = step;
        }
        if every(case.output.checkpoint_every) {
            summary.wall_time_s = timing.wall();
            let state = checkpoint::RunCheckpoint {
                format: checkpoint::FORMAT,
                case: case.name.clone(),
                case_hash: options.case_hash.clone(),
                fluid: fluid.name(),
                step,
                t_s: t,
                dt_s: dt,
                positions_m: x.iter().map(|p| [p.x, p.y]).collect(),
                rest_lengths_m: membrane.rest_lengths(),
                area0_m2: area0,
                last_snapshot,
                last_fields,
                coupler: coupler.state(),
                summary: summary.clone(),
            };
            checkpoint::write(out_dir, &state, fluid)?;
        }
        if every(100) {
            summary.wall_time_s = timing.wall();
            summary.write(out_dir)?;
        }
        if options.progress && last_print.elapsed().as_secs_f64() > 0.2 {
            last_print = Instant::now();
            let elapsed = loop_start.elapsed().as_secs_f64();
            let left = elapsed / (t - t_start).max(1e-300) * (end - t);
            eprint!(
                "\rstep {step:>7}/{total_steps}  t = {t:.5} s  ΔP = {p:.6} Pa  iterations {iterations:>3}  \
                 residual {residual:.1e}  step {step_wall:.3} s  left ~{}   ",
                duration(left)
            );
        }
        if leaving {
            // The next step would carry membrane points out through the outlet, where the
            // fluid has no cells: the capsule has passed the channel, the run is over.
            summary.ended_early = Some(format!(
                "the capsule's front reached x = {front:.6e} m, within one cell ({outlet_margin:.3e} m) \
                 of the outlet, at t = {t:.6e} s"
            ));
            if options.progress {
                eprintln!(
                    "\n{}: stopping",
                    summary.ended_early.as_deref().unwrap_or_default()
                );
            }
            break;
        }
    }
    if last_snapshot != step {
        output::write_snapshot(&snapshots, step, t, &membrane, &x)?;
    }
    let fields_wanted = case.output.fields_every > 0 || !case.output.fields_at.is_empty();
    if fields_wanted && last_fields != step {
        fluid
            .write_fields(out_dir, step, t)
            .map_err(fluid_error("writing the final fields"))?;
    }
    Ok(Ending::Complete)
}

/// `1h02m`, `3m05s`, `12s`.
fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..=59 => format!("{s}s"),
        60..=3599 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, (s % 3600) / 60),
    }
}

/// The step that reaches the next grid point `k·dt` after `t` (or `end`): exactly `dt` when
/// it is `dt` up to round-off. (`(k+1)·dt − k·dt` in floating point takes a handful of values
/// a few ulps apart, which a fluid keying its factorised operator on dt would take for new
/// step sizes: the FEniCSx server refactorised its matrix at almost every step after t = 1 s,
/// tripling the cost of a step there.)
fn next_step_size(t: f64, dt: f64, end: f64) -> f64 {
    let k = (t / dt + 1e-6).floor() + 1.0;
    let target = (k * dt).min(end);
    let step = target - t;
    if (step - dt).abs() <= 1e-9 * dt {
        dt
    } else {
        step
    }
}

/// `t` put exactly on `k·dt` or `end` when within 1e-9·dt of it (no drift from summing dt).
fn snap_to_grid(t: f64, dt: f64, end: f64) -> f64 {
    let on_grid = (t / dt).round() * dt;
    if (end - t).abs() < 1e-9 * dt {
        end
    } else if (on_grid - t).abs() < 1e-9 * dt {
        on_grid
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::{next_step_size, snap_to_grid};

    #[test]
    fn steps_return_to_the_grid_after_a_halved_step_and_end_on_time() {
        let dt = 1e-3;
        assert!((next_step_size(0.0, dt, 1.0) - dt).abs() < 1e-18);
        assert!((next_step_size(0.0105, dt, 1.0) - 0.5 * dt).abs() < 1e-15);
        assert!((next_step_size(0.0110000000001, dt, 1.0) - dt).abs() < 1e-12);
        assert!((next_step_size(0.9995, dt, 1.0) - 0.5e-3).abs() < 1e-15);
        // Summing dt drifts; snapping does not.
        let mut t = 0.0;
        let mut sizes = std::collections::BTreeSet::new();
        for _ in 0..2000 {
            let step = next_step_size(t, dt, 2.0);
            sizes.insert(step.to_bits());
            t = snap_to_grid(t + step, dt, 2.0);
        }
        assert_eq!(t, 2.0);
        // Every step of the grid is exactly dt (it took 16 distinct values a few ulps apart).
        assert_eq!(
            sizes.len(),
            1,
            "{:?}",
            sizes.iter().map(|b| f64::from_bits(*b)).collect::<Vec<_>>()
        );
    }
}
