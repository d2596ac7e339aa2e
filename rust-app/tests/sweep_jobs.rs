//! Running a sweep with a stand-in `capsule` (a shell script, `sweep_common::fake_capsule`):
//! every run gets its own case and command line, a failing run is reported with its exit
//! code and stderr while the others go on, a complete run is not run again, and `sweep.csv`
//! has one row per run with the swept values and the summary fields of that very run.

mod sweep_common;

use capsule::sweep::{run_sweep, RunStatus, Sweep, SweepEvent, SweepOptions};
use std::path::Path;
use std::sync::Mutex;
use sweep_common::{fake_capsule, invocations, scratch, write_sweep};

const FOUR_CA: &str = r#"
base = "base.toml"
name = "ca"
[grid]
"capsule.capillary_number" = [0.02, 0.04, 0.06, 0.1]
[set]
"time.end" = 0.005
"#;

fn options(dir: &Path, jobs: usize) -> SweepOptions {
    SweepOptions {
        dir: dir.join("out"),
        jobs,
        executable: fake_capsule(dir),
    }
}

fn quiet(_: &SweepEvent) {}

/// `sweep.csv` as (header, rows of cells); the stand-in never writes commas into cells.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect());
    let header = lines.next().unwrap();
    (header, lines.collect())
}

#[test]
fn every_run_gets_its_case_failures_are_reported_and_the_others_go_on() {
    let dir = scratch("jobs_failures");
    let sweep = Sweep::from_file(write_sweep(&dir, FOUR_CA)).unwrap();
    let options = options(&dir, 2);
    let events = Mutex::new(Vec::new());
    let record = |event: &SweepEvent| {
        let line = match event {
            SweepEvent::Started { run, .. } => format!("start {}", run.id),
            SweepEvent::Finished { result, .. } => format!("end {}", result.id),
        };
        events.lock().unwrap().push(line);
    };
    let results = run_sweep(&sweep, &options, &record).unwrap();

    let ids: Vec<_> = results.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "capillary_number=0.02",
            "capillary_number=0.04",
            "capillary_number=0.06",
            "capillary_number=0.1"
        ]
    );
    // Each run was called once with its own case file.
    let mut called = invocations(&dir);
    called.sort();
    let mut expected: Vec<String> = results
        .iter()
        .map(|r| r.dir.join("case.toml").display().to_string())
        .collect();
    expected.sort();
    assert_eq!(called, expected);
    assert_eq!(
        events.lock().unwrap().len(),
        8,
        "a start and an end per run"
    );

    assert_eq!(results[0].status, RunStatus::Completed);
    assert_eq!(results[2].status, RunStatus::Completed);
    // Ca_s = 0.04: exit code 3, the stderr log's last lines reported and kept on disk.
    let RunStatus::Failed(failure) = &results[1].status else {
        panic!("{:?}", results[1].status)
    };
    assert_eq!(failure.exit_code, Some(3));
    assert_eq!(failure.reason, "exit code 3");
    assert_eq!(failure.stderr_tail.len(), 3);
    assert_eq!(
        failure.stderr_tail[2],
        "error: the fluid solve failed: singular matrix"
    );
    let log = std::fs::read_to_string(results[1].dir.join("stderr.log")).unwrap();
    assert!(log.contains("singular matrix"));
    // Ca_s = 0.1: exit 0 but `"complete": false` is a failure too.
    let RunStatus::Failed(failure) = &results[3].status else {
        panic!("{:?}", results[3].status)
    };
    assert_eq!(failure.exit_code, Some(0));
    assert!(
        failure.reason.contains("\"complete\": false"),
        "{}",
        failure.reason
    );
    assert!(
        failure
            .reason
            .ends_with(": step 7: the coupling did not converge"),
        "the summary's own error is part of the reason: {}",
        failure.reason
    );

    // The case each run got is the base with the grid value and the `[set]` value.
    let case = capsule_case::case::Case::from_file(results[2].dir.join("case.toml")).unwrap();
    assert_eq!(case.capsules[0].capillary_number, 0.06);
    assert_eq!(case.time.end, 0.005);
    // The sweep file is kept beside the results.
    assert!(options.dir.join("sweep.toml").is_file());
}

#[test]
fn sweep_csv_has_one_row_per_run_with_its_own_summary() {
    let dir = scratch("jobs_csv");
    let sweep = Sweep::from_file(write_sweep(&dir, FOUR_CA)).unwrap();
    let options = options(&dir, 3);
    run_sweep(&sweep, &options, &quiet).unwrap();
    let (header, rows) = read_csv(&options.dir.join("sweep.csv"));
    assert_eq!(
        header,
        [
            "run_id",
            "capsule.capillary_number",
            "peak_pressure_pa",
            "peak_time_s",
            "single_phase_pressure_pa",
            "blocking_factor",
            "area_drift",
            "area_drift_max_abs",
            "steps",
            "mean_coupling_iterations",
            "wall_time_s",
            "complete",
            "error"
        ]
    );
    assert_eq!(rows.len(), 4);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &rows {
        let ca: f64 = row[col("capsule.capillary_number")].parse().unwrap();
        assert_eq!(row[col("run_id")], format!("capillary_number={ca}"));
        match ca {
            // Failed before writing a summary: empty cells, the reason in `error`.
            0.04 => {
                assert_eq!(row[col("peak_pressure_pa")], "");
                assert_eq!(row[col("complete")], "false");
                assert_eq!(row[col("error")], "exit code 3");
            }
            _ => {
                // The stand-in writes peak = 10·Ca_s from the run's own case: the row
                // belongs to the run it names.
                let peak: f64 = row[col("peak_pressure_pa")].parse().unwrap();
                assert!((peak - 10.0 * ca).abs() < 1e-12, "{row:?}");
                assert_eq!(row[col("peak_time_s")], "0.83");
                assert_eq!(row[col("single_phase_pressure_pa")], "0.25");
                assert_eq!(row[col("blocking_factor")], "", "null is an empty cell");
                assert_eq!(row[col("area_drift")], "-0.0009");
                assert_eq!(row[col("steps")], "10");
                assert_eq!(row[col("mean_coupling_iterations")], "4.5");
                let complete = ca != 0.1;
                assert_eq!(row[col("complete")], complete.to_string());
                assert_eq!(row[col("error")].is_empty(), complete);
            }
        }
    }
}

#[test]
fn complete_runs_are_skipped_and_the_rest_rerun() {
    let dir = scratch("jobs_resume");
    let sweep_path = write_sweep(&dir, FOUR_CA);
    let sweep = Sweep::from_file(&sweep_path).unwrap();
    let options = options(&dir, 2);
    run_sweep(&sweep, &options, &quiet).unwrap();
    assert_eq!(invocations(&dir).len(), 4);

    // Second pass: the two complete runs are skipped; the two failed ones run again.
    let results = run_sweep(&sweep, &options, &quiet).unwrap();
    let again = invocations(&dir)[4..].to_vec();
    assert_eq!(again.len(), 2, "{again:?}");
    assert!(again.iter().any(|c| c.contains("capillary_number=0.04")));
    assert!(again.iter().any(|c| c.contains("capillary_number=0.1")));
    assert_eq!(results[0].status, RunStatus::Skipped);
    assert_eq!(results[2].status, RunStatus::Skipped);
    // A skipped run's summary still fills its row.
    let (header, rows) = read_csv(&options.dir.join("sweep.csv"));
    let peak = header.iter().position(|h| h == "peak_pressure_pa").unwrap();
    assert_eq!(rows[0][peak], "0.2");

    // A complete summary for a different case (the sweep's `[set]` changed) is stale.
    std::fs::write(&sweep_path, FOUR_CA.replace("0.005", "0.004")).unwrap();
    let sweep = Sweep::from_file(&sweep_path).unwrap();
    let results = run_sweep(&sweep, &options, &quiet).unwrap();
    assert_eq!(invocations(&dir).len(), 10, "all four run again");
    assert_eq!(results[0].status, RunStatus::Completed);
}

#[test]
fn a_missing_executable_fails_every_run_with_a_reason_and_still_writes_the_table() {
    let dir = scratch("jobs_no_exe");
    let sweep = Sweep::from_file(write_sweep(&dir, FOUR_CA)).unwrap();
    let options = SweepOptions {
        dir: dir.join("out"),
        jobs: 2,
        executable: dir.join("no-such-capsule"),
    };
    let results = run_sweep(&sweep, &options, &quiet).unwrap();
    for result in &results {
        let RunStatus::Failed(failure) = &result.status else {
            panic!("{:?}", result.status)
        };
        assert_eq!(failure.exit_code, None);
        assert!(
            failure.reason.contains("cannot start"),
            "{}",
            failure.reason
        );
    }
    let (_, rows) = read_csv(&options.dir.join("sweep.csv"));
    assert_eq!(rows.len(), 4);
}
