//! `capsule converge` driven as a user would: on the single-phase channel (one steady solve a
//! level) the observed order of the inlet pressure is the discretisation's (2: Q2 velocity on
//! the straight-chord wall), and its GCI covers the distance to an independent finer run;
//! levels already complete are not run again; bad options are refused with exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn capsule(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_capsule"))
        .args(args)
        .current_dir(repo(""))
        .output()
        .expect("the capsule binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("converge_cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The coarse single-phase case on `nx × ny` cells.
fn single_phase(dir: &Path, nx: usize, ny: usize) -> PathBuf {
    let text = std::fs::read_to_string(repo("cases/ci/single_phase_coarse.toml"))
        .unwrap()
        .replace("nx = 81 ", &format!("nx = {nx} "))
        .replace("ny = 9 ", &format!("ny = {ny} "));
    assert!(
        text.contains(&format!("nx = {nx} ")),
        "the case's mesh keys moved"
    );
    let path = dir.join(format!("single_phase_{nx}x{ny}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The scalar `name` of a ladder of `convergence.json`.
fn scalar<'a>(ladder: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    ladder["scalars"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("no scalar {name} in {ladder}"))
}

fn ok(o: &Output) -> String {
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    text
}

#[test]
fn the_single_phase_pressure_converges_at_second_order_within_its_gci() {
    let dir = tmp("order");
    let case = single_phase(&dir, 40, 5);
    let out = dir.join("conv");
    let text = ok(&capsule(&[
        "converge",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    assert!(text.contains("single_phase_pressure_pa"), "{text}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("convergence.json")).unwrap())
            .unwrap();
    let mesh = &report["ladders"][0];
    assert_eq!(mesh["kind"], "mesh");
    let nx: Vec<u64> = mesh["levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["nx"].as_u64().unwrap())
        .collect();
    assert_eq!(nx, [40, 80, 160]);
    let single = scalar(mesh, "single_phase_pressure_pa");
    assert_eq!(single["status"], "converging", "{single}");
    let p = single["observed_order"].as_f64().unwrap();
    assert!((1.8..2.2).contains(&p), "observed order {p}");
    let finest = single["values"][2].as_f64().unwrap();
    let gci = single["uncertainty"].as_f64().unwrap();
    // An independent finer run: its distance to the finest level is within that level's GCI.
    let fine_case = single_phase(&dir, 320, 40);
    let fine_dir = dir.join("fine");
    ok(&capsule(&[
        "run",
        fine_case.to_str().unwrap(),
        "--out",
        fine_dir.to_str().unwrap(),
        "--quiet",
    ]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fine_dir.join("summary.json")).unwrap())
            .unwrap();
    let fine = summary["single_phase_pressure_pa"].as_f64().unwrap();
    eprintln!("order {p:.3}, 160×20: {finest:.8e} ± {gci:.2e}; 320×40: {fine:.8e}");
    assert!(
        (finest - fine).abs() < gci,
        "|{finest} − {fine}| vs GCI {gci}"
    );
    // The capsule scalars of a single-phase case have no values: named, not numbered.
    let peak = scalar(mesh, "peak_pressure_pa");
    assert_eq!(peak["status"], "not_enough_levels");

    // Run again: the levels are complete, nothing is recomputed (the summaries stay).
    let stamp = |k: usize| {
        std::fs::metadata(out.join(format!("levels/mesh_{k}/summary.json")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = (0..3).map(stamp).collect();
    ok(&capsule(&[
        "converge",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    assert_eq!(before, (0..3).map(stamp).collect::<Vec<_>>());
}

#[test]
fn bad_ladders_are_refused_with_exit_code_2() {
    let dir = tmp("bad");
    let case = single_phase(&dir, 40, 5);
    for (flag, value) in [
        ("--ratio", "1"),
        ("--ratio", "9"),
        ("--levels", "0"),
        ("--dt-levels", "40"),
        ("--jitter", "9"),
    ] {
        let o = capsule(&[
            "converge",
            case.to_str().unwrap(),
            flag,
            value,
            "--out",
            dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(
            err.contains(flag) && err.contains(value),
            "{flag} {value}: {err}"
        );
    }
}

#[test]
fn a_ladder_of_one_direction_refines_only_that_direction() {
    let dir = tmp("direction");
    let case = single_phase(&dir, 40, 5);
    for (refine, nx, ny) in [
        ("nx", [40, 80, 160], [5, 5, 5]),
        ("ny", [40, 40, 40], [5, 10, 20]),
    ] {
        let out = dir.join(refine);
        let text = ok(&capsule(&[
            "converge",
            case.to_str().unwrap(),
            "--refine",
            refine,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]));
        assert!(
            text.contains(&format!("mesh ladder of {refine} only")),
            "{text}"
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("convergence.json")).unwrap())
                .unwrap();
        let mesh = &report["ladders"][0];
        assert_eq!(mesh["refine"], refine);
        let levels = mesh["levels"].as_array().unwrap();
        let got =
            |key: &str| -> Vec<u64> { levels.iter().map(|l| l[key].as_u64().unwrap()).collect() };
        assert_eq!((got("nx"), got("ny")), (nx.to_vec(), ny.to_vec()));
        // The representative size is the refined direction's cell size: L/nx or Hs/ny.
        let (length, hs) = (4.5e-3, 0.5e-3);
        for l in levels {
            let h = l["h"].as_f64().unwrap();
            let want = if refine == "nx" {
                length / l["nx"].as_f64().unwrap()
            } else {
                hs / l["ny"].as_f64().unwrap()
            };
            assert!((h / want - 1.0).abs() < 1e-12, "{refine}: h {h} vs {want}");
        }
        let single = scalar(mesh, "single_phase_pressure_pa");
        eprintln!("{refine}: {single}");
        if refine == "nx" {
            // Along the channel the single-phase error is the wall's chords between the
            // columns: second order in L/nx (across it a Poiseuille-like profile is nearly
            // exact in Q2, and ny alone moves ΔP by 6e-5 relative here).
            let p = single["observed_order"].as_f64().unwrap();
            assert!((1.8..2.2).contains(&p), "observed order in L/nx {p}");
        }
    }
}

#[test]
fn a_train_is_refined_capsule_by_capsule() {
    use capsule::converge::{levels, Ladder, Refine};
    use capsule_case::case::Case;
    let case = Case::from_file(repo("cases/ci/train.toml")).unwrap();
    let points: Vec<usize> = case.capsules.iter().map(|c| c.points).collect();
    assert_eq!(points.len(), 2, "the CI train has two capsules");
    let ladder = Ladder {
        levels: 3,
        dt_levels: 0,
        ratio: 2.0,
        refine: Refine::Both,
        jitter: 0,
    };
    let out = tmp("train");
    let ladders = levels(&case, &ladder, &out).unwrap();
    let (is_mesh, mesh) = &ladders[0];
    assert!(*is_mesh);
    for (k, level) in mesh.iter().enumerate() {
        let f = 1usize << k;
        let refined = Case::from_str(level.case_text(), level.dir.join("case.toml")).unwrap();
        // Each capsule's segments refined by 2ᵏ, the mesh with them.
        let got: Vec<usize> = refined.capsules.iter().map(|c| c.points).collect();
        let want: Vec<usize> = points.iter().map(|p| (p - 1) * f + 1).collect();
        assert_eq!(got, want, "level {k}");
        assert_eq!((level.nx, level.ny), (case.mesh.nx * f, case.mesh.ny * f));
        let centres: Vec<f64> = refined.capsules.iter().map(|c| c.centre_x).collect();
        let base: Vec<f64> = case.capsules.iter().map(|c| c.centre_x).collect();
        assert_eq!(centres, base, "level {k}: only the points change");
    }
}

/// `--jitter 2` runs the case's mesh (the mesh ladder's level 0, not run twice) and the two
/// meshes with one and two more cells across, nx and the aspect kept; the spread it reports
/// is the mean and sample standard deviation of the levels' own summaries. On the
/// single-phase channel, whose error is the smooth second-order one of the wall cells, the
/// spread is small and nonzero and the values rise as ny grows (the straight-chord wall's
/// error is negative and shrinks).
#[test]
fn a_jitter_runs_the_neighbouring_meshes_and_reports_their_spread() {
    let dir = tmp("jitter");
    let case = single_phase(&dir, 40, 5);
    let out = dir.join("conv");
    let text = ok(&capsule(&[
        "converge",
        case.to_str().unwrap(),
        "--levels",
        "1",
        "--jitter",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    assert!(text.contains("grid-position spread"), "{text}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("convergence.json")).unwrap())
            .unwrap();
    let jitter = &report["jitter"];
    let meshes: Vec<(u64, u64)> = jitter["levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| (l["nx"].as_u64().unwrap(), l["ny"].as_u64().unwrap()))
        .collect();
    assert_eq!(meshes, [(40, 5), (48, 6), (56, 7)]);
    assert!(
        !out.join("levels/jitter_0").exists(),
        "the case's mesh is mesh_0"
    );
    // The levels' own summaries, read independently of the report.
    let values: Vec<f64> = ["mesh_0", "jitter_1", "jitter_2"]
        .iter()
        .map(|l| {
            let s: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join("levels").join(l).join("summary.json")).unwrap(),
            )
            .unwrap();
            s["single_phase_pressure_pa"].as_f64().unwrap()
        })
        .collect();
    let mean = values.iter().sum::<f64>() / 3.0;
    let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let s = jitter["scalars"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "single_phase_pressure_pa")
        .unwrap();
    assert!((s["mean"].as_f64().unwrap() - mean).abs() <= 1e-15 * mean.abs());
    assert!((s["std"].as_f64().unwrap() - std).abs() <= 1e-12 * std);
    assert!(
        (s["case_minus_mean"].as_f64().unwrap() - (values[0] - mean)).abs() <= 1e-15 * mean.abs()
    );
    assert!(values[0] < values[1] && values[1] < values[2], "{values:?}");
    assert!(std > 0.0 && std < 5e-3 * mean, "{values:?}");
}
