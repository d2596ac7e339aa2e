//! The sweep files of the project: the paper's Fig. 4 and Fig. 5 sweeps expand into exactly
//! the runs the paper's captions name (each case validated), and the CI-sized sweep runs end
//! to end with the real `capsule run` (coarse mesh, 10 steps, about a second).

mod sweep_common;

use capsule::sweep::{run_sweep, RunStatus, Sweep, SweepEvent, SweepOptions};
use std::path::{Path, PathBuf};
use sweep_common::scratch;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

fn quiet(_: &SweepEvent) {}

#[test]
fn fig4_sweep_is_five_capillary_numbers_of_the_fig3_case() {
    let sweep = Sweep::from_file(cases_dir().join("paper/fig4_sweep.toml")).unwrap();
    let runs = sweep.runs(Path::new("results/fig4")).unwrap();
    let cas: Vec<f64> = runs
        .iter()
        .map(|r| r.case.capsules[0].capillary_number)
        .collect();
    assert_eq!(cas, [0.02, 0.04, 0.06, 0.1, 0.2]);
    for run in &runs {
        let c = run.case.capsules[0];
        // Fig. 4's caption: Re = 1, α = 0.1, ā = 1.63 (the Fig. 3 case).
        assert_eq!(run.case.flow.reynolds, 1.0);
        assert_eq!(c.pre_inflation, 0.1);
        assert_eq!(c.radius_ratio, 1.63);
        assert_eq!((run.case.mesh.nx, run.case.mesh.ny), (243, 27));
        assert_eq!(run.case.time.end, 2.0);
    }
}

#[test]
fn fig5_sweep_is_the_full_product_of_ca_radius_and_pre_inflation() {
    let sweep = Sweep::from_file(cases_dir().join("paper/fig5_sweep.toml")).unwrap();
    let runs = sweep.runs(Path::new("results/fig5")).unwrap();
    assert_eq!(runs.len(), 45);
    let mut seen: Vec<(u64, u64, u64)> = runs
        .iter()
        .map(|r| {
            let c = r.case.capsules[0];
            assert_eq!(r.case.flow.reynolds, 1.0);
            (
                (c.capillary_number * 1e4).round() as u64,
                (c.radius_ratio * 1e4).round() as u64,
                (c.pre_inflation * 1e4).round() as u64,
            )
        })
        .collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 45, "every combination once");
    for (ca, a, alpha) in seen {
        assert!([200, 400, 600, 1000, 2000].contains(&ca));
        assert!([12000, 14000, 16300].contains(&a));
        assert!([250, 500, 1000].contains(&alpha));
    }
}

#[test]
fn ci_sweeps_expand_with_the_paper_grid_keys() {
    for (file, paper, runs) in [
        ("sweeps/ci_fig4.toml", "paper/fig4_sweep.toml", 3),
        ("sweeps/ci_fig5.toml", "paper/fig5_sweep.toml", 8),
    ] {
        let ci = Sweep::from_file(cases_dir().join(file)).unwrap();
        let full = Sweep::from_file(cases_dir().join(paper)).unwrap();
        let keys = |s: &Sweep| s.axes.iter().map(|a| a.key.clone()).collect::<Vec<_>>();
        assert_eq!(keys(&ci), keys(&full), "{file}");
        assert_eq!(ci.runs(Path::new("out")).unwrap().len(), runs, "{file}");
    }
}

#[test]
fn ci_fig4_sweep_runs_end_to_end_with_the_real_capsule_run_and_resumes() {
    let dir = scratch("cases_ci_fig4");
    let sweep = Sweep::from_file(cases_dir().join("sweeps/ci_fig4.toml")).unwrap();
    let options = SweepOptions {
        dir: dir.join("out"),
        jobs: 2,
        executable: PathBuf::from(env!("CARGO_BIN_EXE_capsule")),
    };
    let results = run_sweep(&sweep, &options, &quiet).unwrap();
    let mut peaks = Vec::new();
    for result in &results {
        assert_eq!(result.status, RunStatus::Completed, "{}", result.id);
        let s = result.summary.as_ref().unwrap();
        assert_eq!(s.number("steps"), Some(10.0), "{}", result.id);
        // f = ΔP_single / max ΔP_capsule, and a capsule raises the inlet pressure (f < 1).
        let (single, peak) = (
            s.number("single_phase_pressure_pa").unwrap(),
            s.number("peak_pressure_pa").unwrap(),
        );
        let f = s.number("blocking_factor").unwrap();
        assert!((f - single / peak).abs() < 1e-12 * f, "{}", result.id);
        assert!(f < 1.0, "{}: f = {f}", result.id);
        // The single-phase pressure of this coarse mesh is within 1 % of the 27×243 value
        // of docs/PHYSICS.md §5 (0.250406 Pa, gradient form).
        assert!((single / 0.250406 - 1.0).abs() < 0.01, "{single}");
        peaks.push(peak);
        assert!(result.dir.join("timeseries.csv").is_file());
    }
    // Fig. 4's claim already on 10 steps: the stiffer the capsule (lower Ca_s), the higher
    // the inlet pressure.
    assert!(peaks[0] > peaks[1] && peaks[1] > peaks[2], "{peaks:?}");
    let table = std::fs::read_to_string(options.dir.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 4);

    // Again: nothing to run.
    let again = run_sweep(&sweep, &options, &quiet).unwrap();
    assert!(again.iter().all(|r| r.status == RunStatus::Skipped));
    assert_eq!(
        std::fs::read_to_string(options.dir.join("sweep.csv")).unwrap(),
        table
    );
}
