//! `[uncertainty]` of a sweep file: every run gets a coarse companion (its cells and membrane
//! segments divided by `coarsen`), run for real by `capsule sweep`, and `sweep.csv` carries the
//! companion's peak ΔP and blocking factor and the two-level GCI `3|f − f_c|/(r^p − 1)` of
//! each row, computed here again from the two runs' own summaries. Bad `[uncertainty]` tables
//! are refused with exit code 2, the key named.

mod sweep_common;

use std::path::Path;
use std::process::Command;
use sweep_common::{scratch, write_sweep};

fn capsule(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_capsule"))
        .args(args)
        .output()
        .unwrap()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_row_gets_its_coarse_companion_and_a_two_level_gci() {
    let dir = scratch("uncertainty");
    let sweep = write_sweep(
        &dir,
        "base = \"base.toml\"\n[set]\n\"time.end\" = 0.3\n[grid]\n\"capsule.capillary_number\" = [0.06, 0.2]\n\
         [uncertainty]\ncoarsen = 2\norder = 1.0\n",
    );
    let out = dir.join("out");
    let o = capsule(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "the companions are not rows:\n{csv}");
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    for row in &rows {
        let id = row[col("run_id")];
        let fine = summary(&out.join("runs").join(id));
        let coarse = summary(&out.join("runs").join(format!("{id}__coarse")));
        // The companion: 24×4 → 12×2 cells, 16 points (15 segments) → 9 (8 segments).
        assert_eq!(coarse["settings"]["mesh"]["nx"], 12);
        assert_eq!(coarse["settings"]["mesh"]["ny"], 2);
        assert_eq!(coarse["settings"]["capsules"][0]["points"], 9, "{coarse}");
        let r = ((24.0 * 4.0) / (12.0 * 2.0_f64)).sqrt();
        for name in ["peak_pressure_pa", "blocking_factor"] {
            let f = fine[name].as_f64().unwrap();
            let c = coarse[name].as_f64().unwrap();
            let got_c: f64 = row[col(&format!("{name}_coarse"))].parse().unwrap();
            let got_u: f64 = row[col(&format!("{name}_uncertainty"))].parse().unwrap();
            assert_eq!(got_c, c, "{id} {name}");
            let want = 3.0 * (f - c).abs() / (r - 1.0);
            assert!(
                (got_u / want - 1.0).abs() < 1e-12,
                "{id} {name}: {got_u} vs {want}"
            );
            assert!(got_u > 0.0, "{id} {name}: the two levels differ");
        }
    }
}

#[test]
fn bad_uncertainty_tables_are_refused_naming_the_key() {
    let dir = scratch("uncertainty_bad");
    for (table, key) in [
        ("coarsen = 1.0", "uncertainty.coarsen"),
        ("coarsen = 8", "uncertainty.coarsen"),
        ("order = 0", "uncertainty.order"),
        ("order = \"one\"", "uncertainty.order"),
        ("ratio = 2", "uncertainty.ratio"),
    ] {
        let sweep = write_sweep(
            &dir,
            &format!(
                "base = \"base.toml\"\n[grid]\n\"capsule.capillary_number\" = [0.06]\n\
                 [uncertainty]\n{table}\n"
            ),
        );
        let o = capsule(&["sweep", sweep.to_str().unwrap(), "--dry-run"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{table}: {err}");
        assert!(err.contains(key), "{table}: {err}");
    }
}
