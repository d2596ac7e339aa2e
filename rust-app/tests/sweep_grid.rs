//! Expanding a sweep file: the Cartesian product and its run ids, dotted keys set into the
//! nested tables of the case (checked on the validated case, not on the text), and the
//! errors of a key or value the case schema does not accept.

mod sweep_common;

use capsule::sweep::grid::{set_dotted, value_label};
use capsule::sweep::{Sweep, SweepError};
use std::path::Path;
use sweep_common::{scratch, write_sweep};

fn capsule(run: &capsule::sweep::Run) -> capsule_case::case::Capsule {
    run.case
        .capsules
        .first()
        .copied()
        .expect("the base case has a capsule")
}

#[test]
fn grid_is_the_cartesian_product_last_key_fastest_with_readable_ids() {
    let dir = scratch("grid_product");
    let path = write_sweep(
        &dir,
        r#"
base = "base.toml"
[grid]
"capsule.radius_ratio" = [1.2, 1.63]
"capsule.capillary_number" = [0.02, 0.06, 0.2]
"#,
    );
    let sweep = Sweep::from_file(&path).unwrap();
    assert_eq!(sweep.name, "sweep");
    // Keys sorted: capillary_number before radius_ratio, whatever the file order.
    let keys: Vec<_> = sweep.axes.iter().map(|a| a.key.as_str()).collect();
    assert_eq!(keys, ["capsule.capillary_number", "capsule.radius_ratio"]);
    let runs = sweep.runs(&dir.join("out")).unwrap();
    let ids: Vec<_> = runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "capillary_number=0.02__radius_ratio=1.2",
            "capillary_number=0.02__radius_ratio=1.63",
            "capillary_number=0.06__radius_ratio=1.2",
            "capillary_number=0.06__radius_ratio=1.63",
            "capillary_number=0.2__radius_ratio=1.2",
            "capillary_number=0.2__radius_ratio=1.63",
        ]
    );
    for (i, run) in runs.iter().enumerate() {
        assert_eq!(run.index, i);
        assert_eq!(run.dir, dir.join("out").join("runs").join(&run.id));
        let ca = [0.02, 0.06, 0.2][i / 2];
        let a_bar = [1.2, 1.63][i % 2];
        // The validated case carries the swept values and what derives from them:
        // G_s = μV̄/Ca_s with V̄ = Re·μ/(ρ·2Hs) = 1e-3 m/s, a = ā·H0 with H0 = 0.215 mm.
        let c = capsule(run);
        assert_eq!(c.capillary_number, ca);
        assert_eq!(c.radius_ratio, a_bar);
        assert!((c.shear_modulus - 1.0e-3 * 1.0e-3 / ca).abs() < 1e-12 * c.shear_modulus);
        assert!((c.radius - a_bar * 0.215e-3).abs() < 1e-15);
        // Untouched keys keep the base's values.
        assert_eq!(c.pre_inflation, 0.1);
        assert_eq!(run.case.mesh.nx, 24);
        assert_eq!(run.case.name, format!("sweep__{}", run.id));
    }
}

#[test]
fn set_and_nested_grid_tables_reach_the_case_and_create_missing_tables() {
    let dir = scratch("grid_set");
    // `[grid.capsule]` nested-table syntax is the same key as "capsule.pre_inflation";
    // `[coupling]` and `[output]` are absent from the base, so `set` creates them.
    let path = write_sweep(
        &dir,
        r#"
base = "base.toml"
name = "alpha"
[grid.capsule]
pre_inflation = [0.025, 0.05]
[set]
"time.end" = 0.5
"coupling.tolerance" = 1.0e-6
output = { snapshots_every = 3 }
"#,
    );
    let sweep = Sweep::from_file(&path).unwrap();
    assert_eq!(sweep.axes.len(), 1);
    assert_eq!(sweep.axes[0].key, "capsule.pre_inflation");
    let runs = sweep.runs(Path::new("out")).unwrap();
    assert_eq!(runs.len(), 2);
    for (run, alpha) in runs.iter().zip([0.025, 0.05]) {
        assert_eq!(run.id, format!("pre_inflation={alpha}"));
        let c = capsule(run);
        assert_eq!(c.pre_inflation, alpha);
        // a0 = a/(1+α): the derived quantity follows the swept value.
        assert!((c.unstressed_radius - c.radius / (1.0 + alpha)).abs() < 1e-15);
        assert_eq!(run.case.time.end, 0.5);
        assert_eq!(run.case.time.dt, 1.0e-3);
        assert_eq!(run.case.coupling.tolerance, 1.0e-6);
        assert_eq!(run.case.output.snapshots_every, 3);
        assert_eq!(run.case.name, format!("alpha__{}", run.id));
    }
}

#[test]
fn set_dotted_walks_and_creates_nested_tables_and_refuses_non_tables() {
    let mut case: toml::Table = toml::from_str("name = \"x\"\n[capsule]\npoints = 8\n").unwrap();
    set_dotted(&mut case, "capsule.points", toml::Value::Integer(20)).unwrap();
    set_dotted(&mut case, "a.b.c", toml::Value::Float(1.5)).unwrap();
    assert_eq!(case["capsule"]["points"].as_integer(), Some(20));
    assert_eq!(case["a"]["b"]["c"].as_float(), Some(1.5));
    let err = set_dotted(&mut case, "name.first", toml::Value::Integer(1)).unwrap_err();
    assert_eq!(err.blocking, "name");
    assert_eq!(err.kind, "string");
    assert_eq!(err.to_string(), "`name` is a string, not a table");
}

#[test]
fn run_ids_use_short_round_trip_numbers_and_safe_characters() {
    assert_eq!(value_label(&toml::Value::Float(0.02)), "0.02");
    assert_eq!(value_label(&toml::Value::Float(1.0e-5)), "1e-5");
    assert_eq!(value_label(&toml::Value::Float(2.0)), "2");
    assert_eq!(value_label(&toml::Value::Integer(54)), "54");
    let labels = vec!["discretisation".to_string(), "nx".to_string()];
    let disc = toml::Value::String("q2 p1/disc".into());
    let id = capsule::sweep::grid::run_id(&labels, &[&disc, &toml::Value::Integer(54)]);
    assert_eq!(id, "discretisation=q2_p1_disc__nx=54");
}

#[test]
fn clashing_last_segments_fall_back_to_the_full_key() {
    // No two case keys share a last segment today; a made-up pair shows the rule.
    let axes = vec![
        capsule::sweep::Axis {
            key: "a.points".into(),
            values: vec![toml::Value::Integer(1)],
        },
        capsule::sweep::Axis {
            key: "capsule.points".into(),
            values: vec![toml::Value::Integer(2)],
        },
        capsule::sweep::Axis {
            key: "time.dt".into(),
            values: vec![toml::Value::Float(1e-3)],
        },
    ];
    let labels = capsule::sweep::grid::axis_labels(&axes);
    assert_eq!(labels, ["a.points", "capsule.points", "dt"]);
}

fn sweep_error(test: &str, text: &str) -> (SweepError, String) {
    let dir = scratch(test);
    let path = write_sweep(&dir, text);
    let err = Sweep::from_file(&path)
        .and_then(|s| s.runs(Path::new("out")).map(|_| ()))
        .unwrap_err();
    let message = err.to_string();
    eprintln!("{test}: {message}");
    assert!(
        message.contains(&path.display().to_string()),
        "the message names the sweep file: {message}"
    );
    (err, message)
}

#[test]
fn a_key_outside_the_case_schema_is_an_error_naming_the_sweep_file_and_the_key() {
    let (err, message) = sweep_error(
        "grid_unknown_key",
        "base = \"base.toml\"\n[grid]\n\"capsule.capilary_number\" = [0.02]\n",
    );
    assert!(matches!(err, SweepError::Case { .. }), "{err:?}");
    assert_eq!(err.key(), Some("capsule.capilary_number"), "{message}");
    assert!(message.contains("capilary_number"), "{message}");
    assert!(err.is_bad_input());
}

#[test]
fn an_out_of_range_value_is_an_error_naming_the_key_and_the_run() {
    let (err, message) = sweep_error(
        "grid_bad_value",
        "base = \"base.toml\"\n[grid]\n\"capsule.capillary_number\" = [0.06, -0.02]\n",
    );
    assert_eq!(err.key(), Some("capsule.capillary_number"), "{message}");
    assert!(message.contains("capillary_number=-0.02"), "{message}");
    assert!(message.contains("-0.02"), "{message}");
}

#[test]
fn a_key_through_a_non_table_is_an_error() {
    let (err, message) = sweep_error(
        "grid_key_path",
        "base = \"base.toml\"\n[grid]\n\"time.end.value\" = [1.0]\n",
    );
    assert!(matches!(err, SweepError::KeyPath { .. }), "{err:?}");
    assert!(message.contains("`time.end` is a float"), "{message}");
}

#[test]
fn errors_of_the_sweep_file_itself() {
    let cases = [
        ("[grid]\n\"capsule.capillary_number\" = [0.1]\n", "base"),
        ("base = \"base.toml\"\n", "grid"),
        (
            "base = \"base.toml\"\n[grid]\n\"capsule.points\" = []\n",
            "grid.\"capsule.points\"",
        ),
        (
            "base = \"base.toml\"\n[grid]\n\"capsule.points\" = 20\n",
            "grid.\"capsule.points\"",
        ),
        (
            "base = \"base.toml\"\nfluid = \"openfoam\"\n[grid]\n",
            "fluid",
        ),
        ("base = \"base.toml\"\nname = \"a/b\"\n[grid]\n", "name"),
        (
            "base = \"base.toml\"\n[grid]\n[capsule]\npoints = 3\n",
            "capsule",
        ),
        (
            "base = \"base.toml\"\n[grid]\n\"time.end\" = [1.0]\n[set]\n\"time.end\" = 2.0\n",
            "set.\"time.end\"",
        ),
        ("base = \"missing.toml\"\n[grid]\n", "base"),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let (err, message) = sweep_error(&format!("sweep_file_error_{i}"), text);
        assert!(matches!(err, SweepError::Invalid { .. }), "{text}: {err:?}");
        assert_eq!(err.key(), Some(*key), "{text}: {message}");
    }
    let (err, _) = sweep_error(
        "sweep_duplicate",
        "base = \"base.toml\"\n[grid]\n\"capsule.points\" = [20, 20]\n",
    );
    assert!(matches!(
        err,
        SweepError::DuplicateRun {
            first: 0,
            second: 1,
            ..
        }
    ));
}

#[test]
fn an_invalid_base_case_is_reported_against_its_own_file() {
    let dir = scratch("grid_bad_base");
    std::fs::write(dir.join("base.toml"), "[mesh]\nnx = 0\nny = 4\n").unwrap();
    let path = dir.join("sweep.toml");
    std::fs::write(&path, "base = \"base.toml\"\n[grid]\n").unwrap();
    let err = Sweep::from_file(&path).unwrap_err();
    assert!(matches!(err, SweepError::Base { .. }), "{err:?}");
    assert!(err.to_string().contains("base.toml"), "{err}");
}

#[test]
fn set_dotted_addresses_an_array_of_tables_by_a_1_based_index_or_all_at_once() {
    let text = "name = \"t\"\n[[capsule]]\npoints = 8\n[[capsule]]\npoints = 9\n";
    let mut case: toml::Table = toml::from_str(text).unwrap();
    set_dotted(&mut case, "capsule.2.radius_ratio", toml::Value::Float(0.7)).unwrap();
    let caps = case["capsule"].as_array().unwrap();
    assert_eq!(caps[1]["radius_ratio"].as_float(), Some(0.7));
    assert!(caps[0].get("radius_ratio").is_none());
    set_dotted(
        &mut case,
        "capsule[1].radius_ratio",
        toml::Value::Float(0.6),
    )
    .unwrap();
    assert_eq!(case["capsule"][0]["radius_ratio"].as_float(), Some(0.6));
    set_dotted(&mut case, "capsule.points", toml::Value::Integer(20)).unwrap();
    let caps = case["capsule"].as_array().unwrap();
    assert!(caps.iter().all(|c| c["points"].as_integer() == Some(20)));
    // A single [capsule] table is the array of one.
    let mut single: toml::Table = toml::from_str("[capsule]\npoints = 8\n").unwrap();
    set_dotted(&mut single, "capsule.1.points", toml::Value::Integer(30)).unwrap();
    assert_eq!(single["capsule"]["points"].as_integer(), Some(30));
    let err = set_dotted(&mut single, "capsule[2].points", toml::Value::Integer(1)).unwrap_err();
    assert!(
        err.to_string().contains("1 table (indices 1 to 1)"),
        "{err}"
    );
    for bad in ["capsule.3.points", "capsule.0.points", "capsule.2"] {
        let err = set_dotted(&mut case, bad, toml::Value::Integer(1)).unwrap_err();
        assert_eq!(err.kind, "index", "{bad}");
        let text = err.to_string();
        assert!(text.contains("2 tables (indices 1 to 2)"), "{bad}: {text}");
    }
}
