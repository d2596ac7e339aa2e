//! Checkpoint and restart with the Rust fluid, through the real binary on variants of the CI
//! case (`cases/ci/fig3_coarse.toml`: 9×81 cells, 80 points, 30 steps of 1 ms from rest,
//! IQN-ILS reusing 8 steps): a run stopped after step 17 (`--stop-after`, as if killed;
//! checkpoints every 5 steps, so the restart goes back to step 15 and drops rows 16–17) and
//! restarted with `--restart` must reproduce the uninterrupted run: timeseries, coupling log,
//! membrane snapshots and summary, to 1e-12 relative and in fact bit for bit (the files'
//! text is identical). Then the errors: another case, no checkpoint, a finished run.

mod restart_common;

use restart_common::*;
use std::path::Path;

/// The CI case with IQN-ILS (the default is IQN-IMVJ).
const ILS: (&str, &str) = ("[output]", "[coupling]\nscheme = \"iqn-ils\"\n\n[output]");

/// Full run, stopped run, restart; returns (full dir, restarted dir).
fn full_and_restarted(
    tag: &str,
    replace: &[(&str, &str)],
) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = scratch(tag);
    let case = ci_variant(&dir, 5, replace);
    let case = case.to_str().unwrap();
    let (full, part) = (dir.join("full"), dir.join("part"));
    let (full_s, part_s) = (full.to_str().unwrap(), part.to_str().unwrap());
    capsule_ok(&["run", case, "--out", full_s, "--quiet"]);
    capsule_ok(&[
        "run",
        case,
        "--out",
        part_s,
        "--quiet",
        "--stop-after",
        "17",
    ]);
    let stopped = summary(&part);
    assert_eq!(stopped["complete"], false);
    assert_eq!(stopped["steps"], 17);
    let rows = std::fs::read_to_string(part.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 18, "header + steps 0..=17 before the restart");
    assert!(part.join("checkpoint/run.json").is_file());
    capsule_ok(&["run", case, "--restart", part_s, "--quiet"]);
    (full, part)
}

fn assert_same_run(full: &Path, restarted: &Path) {
    assert_csv_close(
        &full.join("timeseries.csv"),
        &restarted.join("timeseries.csv"),
        1e-12,
    );
    assert_csv_close(
        &full.join("coupling_log.csv"),
        &restarted.join("coupling_log.csv"),
        1e-12,
    );
    assert_membranes_close(full, restarted, 1e-12);
    assert_summaries_close(full, restarted, 1e-12, &["wall_time_s"]);
    // Bit for bit: the same text (but the wall times of the steps).
    for f in [
        "timeseries.csv",
        "coupling_log.csv",
        "membrane/membrane_000030.csv",
    ] {
        assert_eq!(
            without_wall_times(&std::fs::read_to_string(full.join(f)).unwrap()),
            without_wall_times(&std::fs::read_to_string(restarted.join(f)).unwrap()),
            "{f} differs in its text"
        );
    }
    assert_eq!(summary(restarted)["complete"], true);
}

#[test]
fn a_stopped_and_restarted_run_reproduces_the_uninterrupted_one_iqn_ils_bdf1() {
    let (full, part) = full_and_restarted("iqn", &[ILS]);
    assert_same_run(&full, &part);
    // The checkpoint carried reused IQN-ILS pairs, the fluid's state and the summary so far.
    let ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(full.join("checkpoint/run.json")).unwrap())
            .unwrap();
    assert_eq!(ck["step"], 30);
    let past = ck["coupler"]["accelerator"]["past_steps"]
        .as_array()
        .unwrap();
    assert!(
        !past.is_empty(),
        "IQN-ILS reuse: pairs of past steps are stored"
    );
    assert_eq!(ck["summary"]["steps"], 30);
    assert!(full.join("checkpoint/fluid/rust_fem.json").is_file());
    assert!(!full.join("checkpoint.tmp").exists() && !full.join("checkpoint.old").exists());
    // The stopped run's snapshot of step 17 (not on the 5-step schedule) is gone.
    assert!(!part.join("membrane/membrane_000017.csv").exists());
}

#[test]
fn a_restart_with_bdf2_and_aitken_reproduces_the_uninterrupted_run() {
    // BDF2 needs u and u_prev back; Aitken is the other accelerator.
    let (full, part) = full_and_restarted(
        "bdf2",
        &[
            ("time_scheme = \"bdf1\"", "time_scheme = \"bdf2\""),
            ("[output]", "[coupling]\nscheme = \"aitken\"\n\n[output]"),
        ],
    );
    assert_same_run(&full, &part);
}

#[test]
fn a_restart_with_imvj_bdf2_kinematics_and_the_stream_function_reproduces_the_run() {
    // The newer memory: IQN-IMVJ's Jacobian, Xⁿ⁻¹ of the BDF2 kinematic update, Uⁿ⁻¹ of the
    // linear-velocity predictor.
    let (full, part) = full_and_restarted(
        "imvj",
        &[
            ("time_scheme = \"bdf1\"", "time_scheme = \"bdf2\""),
            (
                "[output]",
                "[coupling]\nscheme = \"iqn-imvj\"\nsampling = \"stream-function\"\n\
                 predictor = \"linear-velocity\"\n\n[output]",
            ),
        ],
    );
    assert_same_run(&full, &part);
}

#[test]
fn a_restart_of_a_closed_ring_off_the_axis_in_the_full_channel_reproduces_the_run() {
    // The closed ring's 2(80 − 1) rest lengths and positions in the checkpoint, the
    // per-capsule columns with the centroid's y.
    let (full, part) = full_and_restarted(
        "closed",
        &[
            (
                "radius_ratio = 1.63            # ā, a = 0.35045 mm",
                "radius_ratio = 1.0",
            ),
            (
                "centre_x = 0.75e-3             # m, L/6",
                "centre_x = 0.75e-3\ncentre_y = -0.1e-3",
            ),
        ],
    );
    assert_same_run(&full, &part);
    assert_eq!(summary(&part)["domain"], "full");
    let header = std::fs::read_to_string(part.join("timeseries.csv")).unwrap();
    assert!(header.lines().next().unwrap().contains("c1_centroid_y_m"));
}

#[test]
fn without_the_reused_secant_pairs_the_restart_would_differ() {
    // Negative control: the comparison above sees the accelerator's memory. Drop the stored
    // IQN-ILS pairs from the checkpoint and the coupling iterations after step 15 change.
    let dir = scratch("control");
    let case = ci_variant(&dir, 5, &[ILS]);
    let case = case.to_str().unwrap();
    let (full, part) = (dir.join("full"), dir.join("part"));
    capsule_ok(&["run", case, "--out", full.to_str().unwrap(), "--quiet"]);
    capsule_ok(&[
        "run",
        case,
        "--out",
        part.to_str().unwrap(),
        "--quiet",
        "--stop-after",
        "15",
    ]);
    let path = part.join("checkpoint/run.json");
    let mut ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    ck["coupler"]["accelerator"]["past_steps"] = serde_json::json!([]);
    std::fs::write(&path, ck.to_string()).unwrap();
    capsule_ok(&["run", case, "--restart", part.to_str().unwrap(), "--quiet"]);
    let log = |d: &Path| std::fs::read_to_string(d.join("coupling_log.csv")).unwrap();
    assert_ne!(log(&full), log(&part));
}

#[test]
fn the_previous_checkpoint_is_used_when_a_run_died_between_the_renames() {
    let dir = scratch("renames");
    let case = ci_variant(&dir, 5, &[]);
    let case = case.to_str().unwrap();
    let (full, part) = (dir.join("full"), dir.join("part"));
    capsule_ok(&["run", case, "--out", full.to_str().unwrap(), "--quiet"]);
    capsule_ok(&[
        "run",
        case,
        "--out",
        part.to_str().unwrap(),
        "--quiet",
        "--stop-after",
        "12",
    ]);
    // Killed after `checkpoint/` became `checkpoint.old/`, with a half-written `.tmp/`.
    std::fs::rename(part.join("checkpoint"), part.join("checkpoint.old")).unwrap();
    std::fs::create_dir_all(part.join("checkpoint.tmp/fluid")).unwrap();
    capsule_ok(&["run", case, "--restart", part.to_str().unwrap(), "--quiet"]);
    assert_same_run(&full, &part);
}

#[test]
fn restarts_of_another_case_without_a_checkpoint_or_of_a_finished_run_exit_2() {
    let dir = scratch("errors");
    let case = ci_variant(&dir, 5, &[]);
    let case_s = case.to_str().unwrap();
    let part = dir.join("part");
    let part_s = part.to_str().unwrap();
    capsule_ok(&[
        "run",
        case_s,
        "--out",
        part_s,
        "--quiet",
        "--stop-after",
        "6",
    ]);

    // Another case: the same file with one comment more.
    let other = dir.join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&case).unwrap() + "# edited\n",
    )
    .unwrap();
    let o = capsule(&[
        "run",
        other.to_str().unwrap(),
        "--restart",
        part_s,
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another case"), "{}", stderr(&o));
    assert_eq!(
        summary(&part)["steps"],
        6,
        "a refused restart touches nothing"
    );

    // No checkpoint: checkpoint_every = 0.
    let none = dir.join("none");
    let plain = root().join("cases/ci/fig3_coarse.toml");
    let plain = plain.to_str().unwrap();
    capsule_ok(&[
        "run",
        plain,
        "--out",
        none.to_str().unwrap(),
        "--quiet",
        "--stop-after",
        "6",
    ]);
    let o = capsule(&["run", plain, "--restart", none.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no checkpoint"), "{}", stderr(&o));
    assert!(stderr(&o).contains("checkpoint_every"), "{}", stderr(&o));

    // A finished run.
    capsule_ok(&["run", case_s, "--restart", part_s, "--quiet"]);
    let o = capsule(&["run", case_s, "--restart", part_s, "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("finished"), "{}", stderr(&o));

    // --restart and --record together; --restart and another --out.
    let o = capsule(&["run", case_s, "--restart", part_s, "--record", "x.rec"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--record"), "{}", stderr(&o));
    let o = capsule(&["run", case_s, "--restart", part_s, "--out", "elsewhere"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
}
