//! The sharp-interface reference fluid through the command line (`capsule run --fluid sharp`):
//!
//! - on the axis, the full channel's closed ring gives the half channel's mirrored ring's run
//!   (ΔP(t) to 1e-10 relative, coupled to 1e-10; 2e-14 measured): the two ways the load's
//!   polygon is built agree, and the smooth part's sampling does not assume the channel's own
//!   wall data (through the stream function, the full channel's capsule drifted off the axis
//!   by 2e-7 m in 5 steps and ΔP differed by 8e-7 after 12);
//! - a case it cannot run is refused before any step, exit 2, the key named.
//!
//! Its accuracy (the fixed circle against the kink-free solve, the reciprocal theorem, the
//! mesh convergence) is in `rust-fluid/tests/sharp_reference.rs`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("capsule-sharp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn capsule(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_capsule"))
        .args(args)
        .output()
        .unwrap()
}

/// The CI-sized Fig. 3 (81×9 cells, 80 points), quasi-steady, to 12 steps, in `domain`.
fn ci_case(dir: &Path, name: &str, domain: &str, inertia: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
    let text = text
        .replace(
            "length = 4.5e-3                # m, L\n",
            &format!("length = 4.5e-3\ndomain = \"{domain}\"\n"),
        )
        .replace(
            "inertia = \"unsteady\"",
            &format!("inertia = \"{inertia}\""),
        )
        .replace(
            "end = 0.03                     # s: 30 steps",
            "end = 0.012",
        )
        .replace("fields_every = 10", "fields_every = 0")
        + "\n[coupling]\ntolerance = 1.0e-10\nmax_iterations = 200\n";
    assert!(text.contains(&format!("inertia = \"{inertia}\"")) && text.contains("end = 0.012"));
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn pressures(dir: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "inlet_pressure_pa")
        .expect("an inlet_pressure_pa column");
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

fn run(case: &Path, out: &Path) -> std::process::Output {
    capsule(&[
        "run",
        case.to_str().unwrap(),
        "--fluid",
        "sharp",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ])
}

#[test]
fn on_the_axis_the_closed_ring_gives_the_mirrored_half_ring() {
    let dir = tmp("axis");
    let (half, full) = (
        ci_case(&dir, "half", "half", "none"),
        ci_case(&dir, "full", "full", "none"),
    );
    for (case, out) in [(&half, "r_half"), (&full, "r_full")] {
        let o = run(case, &dir.join(out));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (a, b) = (
        pressures(&dir.join("r_half")),
        pressures(&dir.join("r_full")),
    );
    assert_eq!(a.len(), b.len());
    assert!(a.len() >= 12);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / x.abs())
        .fold(0.0, f64::max);
    println!("largest relative difference of ΔP(t): {worst:.2e}");
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-10 * x.abs(),
            "row {k}: half {x:e}, full {y:e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_case_with_inertia_is_refused_before_any_step() {
    let dir = tmp("inertia");
    let case = ci_case(&dir, "unsteady", "half", "unsteady");
    let o = run(&case, &dir.join("r"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("fluid.inertia") && err.contains("unsteady.toml") && err.contains("\"none\""),
        "{err}"
    );
    assert!(!dir.join("r").join("timeseries.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
