//! `capsule check` driven as a user would: the real binary on the shipped cases and on bad
//! ones (exit code 2, a message naming the file and the key, never a panic).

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

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A case file written into this test's temporary directory.
fn temp_case(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_check");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn check_fig3_prints_the_derived_parameters_of_design() {
    let o = capsule(&["check", "cases/paper/fig3.toml"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    for expected in [
        "V̄ = 1.0e-3 m/s",
        "G_s = 1.667e-5 N/m",
        "E = 5.0 Pa",
        "4.996666666666667 Pa", // the full-precision value beside it
        "a = 0.3505 mm",
        "a0 = 0.3186 mm",
        "K = 6.65e-5 N/m",
        "T0 = 0.6653 Pa",
        "T0·h/a = 0.01899 Pa",
        "Ca_s = 0.06",
        "β = 0.43",
        "Re = 1 ",
        "α = 0.1 ",
        "dt_expl = 3.05e-4 … 7.09e-4 s",
        "inertia = unsteady",
        "243 × 27",
    ] {
        assert!(out.contains(expected), "`{expected}` not in:\n{out}");
    }
    // dt = 1e-3 s is above the explicit estimate: a warning, not an error.
    assert!(out.contains("warning: dt = 1e-3 s is above"), "{out}");
    assert!(out.contains("does not need it"), "{out}");
}

#[test]
fn check_json_is_the_case_with_derived_values() {
    let o = capsule(&["check", "cases/paper/fig3.toml", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    // the layout's version, first: what a fluid checks before it reads anything else
    assert_eq!(
        j["schema_version"],
        capsule_case::case::resolved::SCHEMA_VERSION
    );
    assert!(
        stdout(&o).starts_with("{\n  \"schema_version\": "),
        "{}",
        stdout(&o)
    );
    assert_eq!(j["name"], "fig3");
    assert_eq!(j["output"]["dir"], "results/fig3"); // what ./launch reads
    assert_eq!(j["fluid"]["discretisation"], "q2-p1disc");
    let c = &j["capsules"][0];
    assert!((c["youngs_modulus"].as_f64().unwrap() - 4.996666666666667).abs() < 1e-12);
    assert!((c["radius"].as_f64().unwrap() - 0.35045e-3).abs() < 1e-15);
    let d = &j["derived"];
    assert_eq!(d["inertia"], "unsteady");
    let laplace = d["capsules"][0]["laplace_pressure_pa"].as_f64().unwrap();
    assert!((laplace - 0.018985).abs() < 1e-6, "{laplace}");
    assert_eq!(d["capsules"][0]["dt_against_explicit_estimate"], "above");
    assert_eq!(d["steps"], 2000);
    assert_eq!(j["warnings"].as_array().unwrap().len(), 1);
}

#[test]
fn check_prints_the_cost_estimate_it_refuses_cases_by() {
    // The paper mesh: 6561 cells, 2·487·55 + 3·6561 = 73 253 Q2–P1disc unknowns (the Rust
    // fluid's count), 2000 steps, IMVJ over 2·238 unknowns: (476)²·8 B = 1.8 MB.
    let out = stdout(&capsule(&["check", "cases/paper/fig3.toml"]));
    for expected in [
        "cost (estimated from the keys",
        "fluid = 6561 cells, 73253 unknowns",
        "coupling = 2 MB",
        "time loop = 2000 steps",
    ] {
        assert!(out.contains(expected), "`{expected}` not in:\n{out}");
    }
    let single = stdout(&capsule(&["check", "cases/ci/single_phase_coarse.toml"]));
    assert!(single.contains("fluid = 729 cells"), "{single}");
    assert!(!single.contains("coupling = "), "{single}");
}

#[test]
fn check_single_phase_has_no_capsule_rows() {
    let o = capsule(&["check", "cases/ci/single_phase_coarse.toml"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        out.contains("V̄ = 1.0e-3 m/s") && !out.contains("G_s"),
        "{out}"
    );
    assert!(!out.contains("warning"), "{out}");
}

#[test]
fn check_every_shipped_case() {
    for case in [
        "cases/paper/fig3.toml",
        "cases/paper/single_phase.toml",
        "cases/ci/fig3_coarse.toml",
        "cases/ci/single_phase_coarse.toml",
        "cases/ci/law_neo_hookean.toml",
        "cases/ci/law_skalak.toml",
        "cases/ci/bending.toml",
        "cases/scenes/law_neo_hookean.toml",
        "cases/scenes/law_skalak.toml",
        "cases/scenes/bending.toml",
    ] {
        let o = capsule(&["check", case]);
        assert_eq!(o.status.code(), Some(0), "{case}: {}", stderr(&o));
    }
}

/// The bad case exits 2 with `capsule: FILE...: KEY...` on stderr and nothing on stdout.
fn assert_rejected(o: &Output, file: &str, key: &str, value: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("capsule: "), "{err}");
    assert!(err.contains(file), "file {file} not in: {err}");
    assert!(err.contains(&format!("`{key}`")), "key {key} not in: {err}");
    assert!(err.contains(value), "value {value} not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.stdout.is_empty());
}

#[test]
fn bad_value_exits_2_naming_file_key_and_value() {
    let o = capsule(&["check", "rust-case/tests/data/poisson_ratio_half.toml"]);
    assert_rejected(
        &o,
        "poisson_ratio_half.toml:16:1",
        "capsule.poisson_ratio",
        "= 0.5",
    );
}

#[test]
fn unknown_key_exits_2() {
    let o = capsule(&["check", "rust-case/tests/data/unknown_key.toml"]);
    assert_rejected(
        &o,
        "unknown_key.toml:8:1",
        "fluid.viscosty",
        "unknown field",
    );
}

#[test]
fn capsule_in_the_wall_exits_2() {
    let o = capsule(&[
        "check",
        "rust-case/tests/data/capsule_at_throat.toml",
        "--json",
    ]);
    assert_rejected(&o, "capsule_at_throat.toml", "capsule.centre_x", "2.25e-3");
}

#[test]
fn toml_syntax_and_type_errors_exit_2() {
    let fig3 = std::fs::read_to_string(repo("cases/paper/fig3.toml")).unwrap();
    let typed = temp_case(
        "typed.toml",
        &fig3.replace("points = 238", "points = \"many\""),
    );
    let o = capsule(&["check", typed.to_str().unwrap()]);
    assert_rejected(&o, "typed.toml:", "capsule.points", "\"many\"");
    let broken = temp_case("broken.toml", &fig3.replace("dt = 1.0e-3", "dt = 1.0e-3 s"));
    let o = capsule(&["check", broken.to_str().unwrap()]);
    assert_rejected(&o, "broken.toml:", "time.dt", "expected");
}

#[test]
fn missing_file_exits_2() {
    let o = capsule(&["check", "cases/no_such_case.toml"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("capsule: cases/no_such_case.toml: cannot read"),
        "{err}"
    );
}

#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    for args in [
        &["check"][..],
        &["frobnicate"][..],
        &[][..],
        &["check", "a", "b"][..],
    ] {
        let o = capsule(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    let o = capsule(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    for cmd in ["check", "mesh", "run"] {
        assert!(stdout(&o).contains(cmd), "{}", stdout(&o));
    }
}

#[test]
fn check_prints_the_membrane_law_and_the_bending_modulus() {
    let o = capsule(&["check", "cases/scenes/law_skalak.toml"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    for expected in [
        "law = skalak",
        "C = 1 ",
        "K_0 = 6.667e-5 N/m",
        "(1.002 K)",
        "K_t = 8.767e-5 N/m",
        "T0 = 0.7700 Pa",
        "pre-stress T(1+α) of the law",
        "κ = 0 ",
        "(8/π)μΔx/K_t",
    ] {
        assert!(out.contains(expected), "`{expected}` not in:\n{out}");
    }
    let o = capsule(&["check", "cases/scenes/bending.toml", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("valid JSON");
    assert_eq!(
        j["schema_version"],
        capsule_case::case::resolved::SCHEMA_VERSION
    );
    assert_eq!(j["capsules"][0]["law"], "hookean");
    assert_eq!(j["capsules"][0]["bending_modulus"], 1e-13);
    let d = &j["derived"]["capsules"][0];
    assert_eq!(
        d["tangent_line_stiffness_n_per_m"],
        j["capsules"][0]["line_stiffness"]
    );
    // bending shortens the explicit estimate: 8μ/(K k + κ k³) < (8/π)μΔx/K
    let lo = d["explicit_stability_dt_s"][0].as_f64().unwrap();
    let dx = j["derived"]["cell_size_m"][0].as_f64().unwrap();
    let k_line = j["capsules"][0]["line_stiffness"].as_f64().unwrap();
    let k = std::f64::consts::PI / dx;
    let expected = 8.0 * 1e-3 / (k_line * k + 1e-13 * k * k * k);
    assert!(
        (lo - expected).abs() <= 1e-12 * expected,
        "{lo} vs {expected}"
    );
    let out = stdout(&capsule(&["check", "cases/scenes/bending.toml"]));
    assert!(
        out.contains("κ = 1.000e-13 N·m") && out.contains("κ/(G_s a²) = 0.0489"),
        "{out}"
    );
    assert!(out.contains("8μ/(K_t k + κk³)"), "{out}");
}

#[test]
fn bad_membrane_law_keys_exit_2_naming_key_value_and_expectation() {
    let base = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
    for (name, line, key, value, expected) in [
        (
            "bad_law.toml",
            "law = \"mooney\"",
            "capsule.law",
            "mooney",
            "neo-hookean",
        ),
        (
            "bad_bending.toml",
            "bending_modulus = -1e-13",
            "capsule.bending_modulus",
            "-1e-13",
            "≥ 0",
        ),
        (
            "bad_skalak.toml",
            "skalak_c = -0.7",
            "capsule.skalak_c",
            "-0.7",
            "C > −1/2",
        ),
    ] {
        let text = base.replace("points = 80", &format!("{line}\npoints = 80"));
        let path = temp_case(name, &text);
        let o = capsule(&["check", path.to_str().unwrap()]);
        assert_rejected(&o, name, key, value);
        assert!(stderr(&o).contains(expected), "{}", stderr(&o));
    }
}

#[test]
fn check_shows_every_capsule_of_a_train_and_the_contact_and_json_carries_them() {
    let o = capsule(&["check", "cases/scenes/train.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for k in 1..=3 {
        assert!(
            text.contains(&format!("capsule {k} of 3 ([[capsule]])")),
            "{text}"
        );
    }
    for x in ["x_c = 0.8000 mm", "x_c = 2.000 mm", "x_c = 3.200 mm"] {
        assert!(text.contains(x), "{x}\n{text}");
    }
    assert!(text.contains("contact (docs/PHYSICS.md §10)") && text.contains("harmonic"));
    assert!(text.contains("gap to the nearest other capsule"));
    let o = capsule(&["check", "cases/scenes/train.toml", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        j["schema_version"],
        capsule_case::case::resolved::SCHEMA_VERSION
    );
    let xs: Vec<f64> = j["capsules"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["centre_x"].as_f64().unwrap())
        .collect();
    assert_eq!(xs, [0.8e-3, 2.0e-3, 3.2e-3]);
    assert_eq!(j["derived"]["capsules"].as_array().unwrap().len(), 3);
    assert_eq!(j["contact"]["model"], "harmonic");
    let range = j["contact"]["range"].as_f64().unwrap();
    assert_eq!(range, j["derived"]["cell_size_m"][0].as_f64().unwrap());
}
