//! `run_case` with the fake fluid: the run directory's files, the start-up exclusion of the
//! peak, rigid translation of a pre-stressed capsule, and what an error leaves behind.

#[path = "../../rust-coupling/tests/coupling_common.rs"]
mod common;

use capsule::run::output::TIMESERIES_HEADER;
use capsule::run::{prepare_run_dir, run_case, PreviousRun, RunError};
use capsule_case::case::{CouplingScheme, InitialFlow};
use capsule_coupling::fluid::fake::{FakeFluid, FakeFluidParams};
use capsule_coupling::fluid::{FluidError, FluidSolver, StepResult};
use common::*;
use nalgebra::Vector2;
use std::path::Path;

const DT: f64 = 1e-3;
const P_SINGLE: f64 = 0.25;

fn startup_fluid(mobility: f64) -> FakeFluid {
    FakeFluid::new(FakeFluidParams {
        translation: Vector2::new(1e-3, 0.0),
        mobility,
        single_phase_pressure: P_SINGLE,
        pressure_per_force: 2.0e4,
        startup: Some((7.7, 0.01)),
    })
}

/// Rows of a CSV file: header and the numbers of each row.
fn read_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let width = header.split(',').count();
    let rows = lines
        .map(|l| {
            let r: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(r.len(), width, "{l}");
            r
        })
        .collect();
    (header, rows)
}

fn read_summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_run_writes_the_timeseries_snapshots_fields_and_a_complete_summary() {
    let dir = scratch_dir("outputs");
    let steps = 150;
    let mut case = seed_case(24, DT, steps, &dir);
    case.output.snapshots_every = 50;
    case.output.fields_every = 100;
    let mut fluid = startup_fluid(10.0);
    let summary = run_case(&case, &mut fluid, &dir, false).unwrap();

    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(header, TIMESERIES_HEADER);
    assert_eq!(rows.len(), steps + 1);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k as f64);
        assert!(
            (r[1] - k as f64 * DT).abs() < 1e-15,
            "t = {} at step {k}",
            r[1]
        );
    }
    // The fake fluid's pressure at the end of each step is P1 + κΣ|F| + A e^{−t/τ}.
    assert!(
        rows[1][3] > 7.0 && rows[1][3] < 7.7,
        "start-up spike {}",
        rows[1][3]
    );

    // Start-up: A e^{−t/τ} ≤ 1 % of P1 from t = τ ln(A/(0.01 P1)) = 0.0803 s, i.e. the
    // first step end at or after it, 0.081 s.
    let s = read_summary(&dir);
    let t_startup = s["startup_excluded_until_s"].as_f64().unwrap();
    assert!((t_startup - 0.081).abs() < 1e-12, "{t_startup}");
    // The peak is the largest ΔP from then on, not the spike.
    let (peak_row, peak) = rows
        .iter()
        .filter(|r| r[1] >= t_startup)
        .map(|r| (r[0], r[3]))
        .fold(
            (0.0, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
    assert_eq!(s["peak_pressure_pa"].as_f64().unwrap(), peak);
    assert_eq!(
        s["peak_time_s"].as_f64().unwrap(),
        rows[peak_row as usize][1]
    );
    assert!(peak < 0.5 * rows[1][3]);
    assert!((s["blocking_factor"].as_f64().unwrap() - P_SINGLE / peak).abs() < 1e-15);
    assert_eq!(s["single_phase_pressure_pa"].as_f64().unwrap(), P_SINGLE);

    for key in [
        "case",
        "fluid",
        "complete",
        "peak_pressure_pa",
        "peak_time_s",
        "single_phase_pressure_pa",
        "blocking_factor",
        "area_drift",
        "steps",
        "rejected_steps",
        "mean_coupling_iterations",
        "wall_time_s",
        "startup_excluded_until_s",
        "settings",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks `{key}`");
    }
    assert_eq!(s["complete"], true);
    assert_eq!(s["steps"], steps);
    assert_eq!(s["rejected_steps"], 0);
    assert_eq!(s["settings"]["time"]["dt"].as_f64().unwrap(), DT);
    let a0 = rows[0][4];
    let drift = s["area_drift"]["final"].as_f64().unwrap();
    assert!((drift - (rows[steps][4] / a0 - 1.0)).abs() < 1e-15);
    assert!(
        drift < 0.0,
        "the pre-stressed capsule shrinks in the resistive fake fluid"
    );
    let mean = s["mean_coupling_iterations"].as_f64().unwrap();
    let from_csv = rows[1..].iter().map(|r| r[9]).sum::<f64>() / steps as f64;
    assert!((mean - from_csv).abs() < 1e-12);
    assert_eq!(summary.steps, steps);
    // Startup probe: one solve per step up to t_startup plus its confirmation window.
    assert!(s["startup_probe_solves"].as_u64().unwrap() >= 81);

    // Snapshots at 0, every 50 steps, and the end; fields at 0, 100, and the end.
    for k in [0, 50, 100, 150] {
        let (h, pts) = read_csv(&dir.join(format!("membrane/membrane_{k:06}.csv")));
        assert_eq!(h, "x_m,y_m,fx_n_per_m,fy_n_per_m,tension_pa");
        assert_eq!(pts.len(), 24);
        let front = pts.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(front, rows[k][6], "front_x of snapshot {k}");
        assert!(dir.join(format!("membrane/membrane_{k:06}.vtk")).is_file());
    }
    assert!(!dir.join("membrane/membrane_000010.csv").exists());
    for k in [0, 100, 150] {
        assert!(
            dir.join(format!("fields/fake_{k:06}.json")).is_file(),
            "fields {k}"
        );
    }
    let vtk = std::fs::read_to_string(dir.join("membrane/membrane_000150.vtk")).unwrap();
    assert!(vtk.contains("POINTS 24 double") && vtk.contains("LINES 1 25"));
}

#[test]
fn a_pre_stressed_capsule_in_a_uniform_flow_translates_rigidly() {
    let dir = scratch_dir("rigid");
    let steps = 200;
    let v0 = 1.3e-3;
    let mut case = seed_case(32, DT, steps, &dir);
    case.flow.initial = InitialFlow::Steady;
    let mut fluid = fake(v0, 0.0);
    run_case(&case, &mut fluid, &dir, false).unwrap();
    let (_, x0) = capsule_membrane::Membrane::from_capsule(case.capsules.first().unwrap());
    let (_, x_end) = read_csv(&dir.join(format!("membrane/membrane_{steps:06}.csv")));
    let t = steps as f64 * DT;
    for (p, q) in x_end.iter().zip(&x0) {
        assert!(
            (p[0] - (q.x + v0 * t)).abs() < 1e-15,
            "{} vs {}",
            p[0],
            q.x + v0 * t
        );
        assert!((p[1] - q.y).abs() < 1e-18);
    }
    let s = read_summary(&dir);
    assert!(s["area_drift"]["max_abs"].as_f64().unwrap() < 1e-12);
    assert_eq!(s["startup_excluded_until_s"].as_f64().unwrap(), 0.0);
    assert_eq!(s["startup_probe_solves"], 0);
    // Pre-stressed and at rest relative to the fluid: the tension stays T0 = αE/(1−ν²).
    let case_t0 = case.capsules[0].pre_stress;
    let (_, rows) = read_csv(&dir.join("timeseries.csv"));
    for r in &rows {
        assert!((r[8] / case_t0 - 1.0).abs() < 1e-9, "{} vs {case_t0}", r[8]);
    }
}

/// A fake fluid that fails at its `fail_at`-th commit attempt's solve.
struct FailingFluid {
    inner: FakeFluid,
    fail_after_time: f64,
}

impl FluidSolver for FailingFluid {
    fn name(&self) -> String {
        "failing fake".into()
    }
    fn initialise(&mut self) -> Result<(), FluidError> {
        self.inner.initialise()
    }
    fn solve_step(
        &mut self,
        dt: f64,
        x: &[Vector2<f64>],
        f: &[Vector2<f64>],
    ) -> Result<StepResult, FluidError> {
        if !x.is_empty() && self.inner.time() >= self.fail_after_time {
            return Err(FluidError::Solve("injected factorisation failure".into()));
        }
        self.inner.solve_step(dt, x, f)
    }
    fn commit(&mut self) -> Result<(), FluidError> {
        self.inner.commit()
    }
    fn rewind(&mut self) -> Result<(), FluidError> {
        self.inner.rewind()
    }
    fn single_phase_pressure(&mut self) -> Result<f64, FluidError> {
        self.inner.single_phase_pressure()
    }
    fn write_fields(&mut self, d: &Path, s: usize, t: f64) -> Result<(), FluidError> {
        self.inner.write_fields(d, s, t)
    }
}

#[test]
fn an_error_mid_run_leaves_an_incomplete_summary_and_a_readable_timeseries() {
    let dir = scratch_dir("error");
    let case = seed_case(24, DT, 100, &dir);
    let mut fluid = FailingFluid {
        inner: startup_fluid(10.0),
        fail_after_time: 0.0295,
    };
    let err = run_case(&case, &mut fluid, &dir, false).unwrap_err();
    let msg = capsule::run::error_chain(&err); // the message and its causes, as printed
    assert!(msg.contains("step 31") && msg.contains("injected"), "{msg}");
    let s = read_summary(&dir);
    assert_eq!(s["complete"], false);
    assert!(s["error"].as_str().unwrap().contains("injected"));
    assert_eq!(s["steps"], 30);
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(header, TIMESERIES_HEADER);
    assert_eq!(rows.len(), 31);
}

#[test]
fn rejected_steps_are_retried_with_half_the_step_and_the_run_returns_to_the_grid() {
    let dir = scratch_dir("retry");
    let steps = 10;
    let mut case = seed_case(40, DT, steps, &dir);
    case.flow.initial = InitialFlow::Steady;
    case.coupling.scheme = CouplingScheme::Constant;
    case.coupling.relaxation = 1.0;
    case.coupling.max_iterations = 60;
    // Plain fixed point at stiffness 1.5 diverges at dt and converges at dt/2; at dt/2 it
    // softens the shape, and the stiffness falls below 1, so later steps converge at dt.
    let (m, x0) = seed_membrane(40);
    let mut fluid = fake(1e-3, mobility_for_stiffness(&m, &x0, DT, 1.5));
    let summary = run_case(&case, &mut fluid, &dir, false).unwrap();
    assert!(summary.rejected_steps >= 1);
    let (_, rows) = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(rows[1][2], 0.5 * DT, "first step halved");
    // The retried step and the step back to the grid are flagged if the peak is one of them.
    let short: Vec<f64> = rows
        .iter()
        .filter(|r| r[2] < DT * (1.0 - 1e-9))
        .map(|r| r[1])
        .collect();
    let peak_t = summary.peak_time_s.expect("a peak");
    assert_eq!(
        summary.peak_after_retry,
        short.iter().any(|&t| (t - peak_t).abs() < 1e-15)
    );
    assert!((rows.last().unwrap()[1] - steps as f64 * DT).abs() < 1e-15);
    assert_eq!(summary.steps, rows.len() - 1);
    let log = std::fs::read_to_string(dir.join("coupling_log.csv")).unwrap();
    let rejected_rows = log
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(4) == Some("0"));
    assert!(rejected_rows.count() >= 1);
}

#[test]
fn a_single_phase_case_is_one_steady_solve() {
    let dir = scratch_dir("single");
    let mut case = seed_case(24, DT, 10, &dir);
    case.capsules.clear();
    let mut fluid = fake(0.0, 0.0);
    run_case(&case, &mut fluid, &dir, false).unwrap();
    let s = read_summary(&dir);
    assert_eq!(s["complete"], true);
    assert_eq!(s["single_phase_pressure_pa"].as_f64().unwrap(), P_SINGLE);
    assert_eq!(fluid.solves, 0);
    assert!(!dir.join("timeseries.csv").exists());
}

#[test]
fn a_finished_run_is_not_overwritten_without_force() {
    let dir = scratch_dir("overwrite");
    let mut case = seed_case(24, DT, 20, &dir);
    case.output.snapshots_every = 5;
    assert_eq!(prepare_run_dir(&dir, false).unwrap(), PreviousRun::None);
    run_case(&case, &mut startup_fluid(1.0), &dir, false).unwrap();
    let err = prepare_run_dir(&dir, false).unwrap_err();
    assert!(matches!(err, RunError::FinishedRunExists { .. }));
    assert!(err.to_string().contains("--force"), "{err}");
    // Forced: every old output goes, so a shorter run leaves no stale snapshot.
    assert_eq!(prepare_run_dir(&dir, true).unwrap(), PreviousRun::Forced);
    assert!(!dir.join("membrane/membrane_000020.csv").exists());
    assert!(!dir.join("summary.json").exists());
    // An incomplete run (a summary capsule wrote, complete: false) is replaced without --force.
    capsule::run::Summary::new(&case, "rust q2-p1disc".into())
        .write(&dir)
        .unwrap();
    assert_eq!(
        prepare_run_dir(&dir, false).unwrap(),
        PreviousRun::Incomplete
    );
    // A summary.json that is not ours is refused.
    std::fs::write(dir.join("summary.json"), "not json").unwrap();
    assert!(matches!(
        prepare_run_dir(&dir, false),
        Err(RunError::ForeignRunDirectory { .. })
    ));
}
