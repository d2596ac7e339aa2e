//! Eighty malformed case files, each a copy of the CI case with one thing wrong — a value out
//! of its range, of the wrong type, absurdly large or small, a key unknown or missing, a
//! capsule that cannot fit — given to `capsule check` and `capsule run` as a user would: every
//! one exits with code 2 within a second, names the key, and never panics (issue 12).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// The CI case with `from` replaced by `to` (`from` must occur in it).
fn variant(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "`{from}` is not in the CI case");
    base.replacen(from, to, 1)
}

/// (what is wrong, the case text, the key the message must name)
fn malformed() -> Vec<(String, String, &'static str)> {
    let base = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
    let mut out = Vec::new();
    let mut bad = |from: &str, to: &str, key: &'static str| {
        out.push((format!("{from} → {to}"), variant(&base, from, to), key));
    };
    // Out of range, wrong type, absurd, for each numeric key.
    for (key, line, values) in [
        (
            "channel.hs",
            "hs = 0.5e-3 ",
            &["0.0", "-1e-3", "\"wide\"", "nan", "inf"][..],
        ),
        (
            "channel.h0",
            "h0 = 0.215e-3 ",
            &["0.0", "1.0e-3", "-0.1", "true"][..],
        ),
        (
            "channel.length",
            "length = 4.5e-3 ",
            &["0.0", "-4.5e-3", "[1, 2]"][..],
        ),
        (
            "mesh.nx",
            "nx = 81 ",
            &["0", "-3", "81.5", "\"81\"", "10000000"][..],
        ),
        ("mesh.ny", "ny = 9 ", &["0", "-1", "9.0", "10000000"][..]),
        (
            "fluid.density",
            "density = 1000.0 ",
            &["0.0", "-1000.0", "\"water\""][..],
        ),
        (
            "fluid.viscosity",
            "viscosity = 1.0e-3 ",
            &["0.0", "-1e-3", "1e300", "inf"][..],
        ),
        (
            "fluid.discretisation",
            "discretisation = \"q2-p1disc\"",
            &["\"p2-p1\"", "2"][..],
        ),
        (
            "fluid.viscous_form",
            "viscous_form = \"gradient\"",
            &["\"laplacian\""][..],
        ),
        (
            "fluid.inertia",
            "inertia = \"unsteady\"",
            &["\"some\"", "false"][..],
        ),
        (
            "fluid.time_scheme",
            "time_scheme = \"bdf1\"",
            &["\"bdf3\"", "\"rk4\""][..],
        ),
        (
            "flow.reynolds",
            "reynolds = 1.0 ",
            &["0.0", "-1.0", "1e9", "\"one\""][..],
        ),
        ("flow.initial", "initial = \"rest\"", &["\"moving\""][..]),
        (
            "capsule.radius_ratio",
            "radius_ratio = 1.63 ",
            &["0.0", "-1.63", "\"big\""][..],
        ),
        (
            "capsule.capillary_number",
            "capillary_number = 0.06 ",
            &["0.0", "-0.06", "\"soft\""][..],
        ),
        (
            "capsule.poisson_ratio",
            "poisson_ratio = 0.499 ",
            &["0.5", "-1.0", "0.7", "nan"][..],
        ),
        (
            "capsule.thickness",
            "thickness = 1.0e-5 ",
            &["0.0", "-1e-5"][..],
        ),
        (
            "capsule.pre_inflation",
            "pre_inflation = 0.1 ",
            &["-0.1", "\"some\""][..],
        ),
        (
            "capsule.points",
            "points = 80 ",
            &["7", "0", "-80", "80.5", "1000000"][..],
        ),
        (
            "capsule.centre_x",
            "centre_x = 0.75e-3 ",
            &["0.0", "0.2e-3", "4.4e-3", "2.25e-3", "-1.0"][..],
        ),
        (
            "time.dt",
            "dt = 1.0e-3 ",
            &["0.0", "-1e-3", "1e-300", "0.5", "\"1ms\""][..],
        ),
        (
            "time.end",
            "end = 0.03 ",
            &["0.0", "1e-4", "1e300", "-1.0"][..],
        ),
        (
            "output.fields_every",
            "fields_every = 10",
            &["-1", "1.5"][..],
        ),
        (
            "output.snapshots_every",
            "snapshots_every = 5",
            &["-5", "\"often\""][..],
        ),
    ] {
        for v in values {
            let leaf = key.rsplit('.').next().unwrap();
            bad(line.trim_end(), &format!("{leaf} = {v}"), key);
        }
    }
    // A capsule too large for its place: the position is named, with the radius.
    bad(
        "radius_ratio = 1.63 ",
        "radius_ratio = 5.0 ",
        "capsule.centre_x",
    );
    // Unknown keys and tables, a missing one, both alternatives, syntax.
    bad("[mesh]", "[mesh]\nnz = 4", "mesh.nz");
    bad("[fluid]", "[fluid]\nviscosty = 1.0e-3", "fluid.viscosty");
    bad("[time]", "[timing]\nfoo = 1\n[time]", "timing");
    bad(
        "radius_ratio = 1.63 ",
        "radius_ratio = 1.63\nradius = 3e-4 #",
        "capsule.radius_ratio",
    );
    bad("reynolds = 1.0 ", "#", "flow.reynolds");
    bad("dt = 1.0e-3 ", "#", "time.dt");
    bad(
        "[output]",
        "[coupling]\ntolerance = 0.0\n[output]",
        "coupling.tolerance",
    );
    bad(
        "[output]",
        "[coupling]\nscheme = \"newton\"\n[output]",
        "coupling.scheme",
    );
    bad(
        "[output]",
        "[coupling]\nsampling = \"nearest\"\n[output]",
        "coupling.sampling",
    );
    bad(
        "[output]",
        "[coupling]\nkink_correction = \"global\"\n[output]",
        "coupling.kink_correction",
    );
    // The local kink correction is calibrated for the stream-function transfer only.
    bad(
        "[output]",
        "[coupling]\nsampling = \"basis\"\nkink_correction = \"local\"\n[output]",
        "coupling.kink_correction",
    );
    // The kink field: Stokes flow only (the CI case is unsteady).
    bad(
        "[output]",
        "[coupling]\nkink_correction = \"field\"\n[output]",
        "coupling.kink_correction",
    );
    bad(
        "[output]",
        "[coupling]\nstream_spline = \"b-spline\"\n[output]",
        "coupling.stream_spline",
    );
    // Too few cells for the stream function's spline ends (a panic before they were checked).
    bad("nx = 81 ", "nx = 2 ", "mesh.nx");
    // The spline is the stream function's: refused with the basis sampling.
    bad(
        "[output]",
        "[coupling]\nsampling = \"basis\"\nstream_spline = \"quasi-interpolating\"\n[output]",
        "coupling.stream_spline",
    );
    out.push((
        "ny = 1 with the quasi-interpolating spline".into(),
        variant(
            &variant(&base, "ny = 9 ", "ny = 1 "),
            "[output]",
            "[coupling]\nstream_spline = \"quasi-interpolating\"\n[output]",
        ),
        "mesh.ny",
    ));
    out
}

#[test]
fn eighty_malformed_cases_each_exit_2_naming_the_key_within_a_second() {
    let cases = malformed();
    assert!(cases.len() >= 80, "{} cases", cases.len());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("malformed_cases");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let run_dir = dir.join("run");
    let run_dir = run_dir.to_str().unwrap();
    for (k, (what, text, key)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad_{k:02}.toml"));
        std::fs::write(&path, text).unwrap();
        for sub in ["check", "run"] {
            let start = Instant::now();
            let mut command = Command::new(env!("CARGO_BIN_EXE_capsule"));
            command.arg(sub).arg(&path);
            if sub == "run" {
                command.args(["--out", run_dir]);
            }
            let o = command.output().unwrap();
            let elapsed = start.elapsed().as_secs_f64();
            let err = String::from_utf8_lossy(&o.stderr);
            let leaf = key.rsplit('.').next().unwrap();
            assert_eq!(
                o.status.code(),
                Some(2),
                "{sub} {what}: exit {:?}\n{err}",
                o.status
            );
            assert!(
                err.contains(leaf),
                "{sub} {what}: the key `{key}` is not named:\n{err}"
            );
            assert!(
                err.contains(path.to_str().unwrap()),
                "{sub} {what}: no file named:\n{err}"
            );
            assert!(!err.contains("panicked"), "{sub} {what}: a panic\n{err}");
            assert!(elapsed < 1.0, "{sub} {what}: {elapsed:.2} s");
        }
    }
}

#[test]
fn malformed_capsule_trains_and_contacts_exit_2_naming_the_key() {
    let base = std::fs::read_to_string(repo("cases/ci/train.toml")).unwrap();
    let second = "centre_x = 1.43e-3";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "off the axis, through the wall",
            variant(&base, second, "centre_x = 1.43e-3\ncentre_y = 0.25e-3"),
            "capsule[2].centre_y",
        ),
        (
            "overlapping",
            variant(&base, second, "centre_x = 1.2e-3"),
            "capsule[2].centre_x",
        ),
        (
            "through the outlet",
            variant(&base, second, "centre_x = 5.9e-3"),
            "capsule[2].centre_x",
        ),
        (
            "an unknown key in the second table",
            variant(&base, second, "centre_x = 1.43e-3\ncentre_z = 0.0"),
            "centre_z",
        ),
        (
            "too few points",
            variant(
                &base,
                "points = 40\ncentre_x = 1.43e-3",
                "points = 3\ncentre_x = 1.43e-3",
            ),
            "capsule[2].points",
        ),
        (
            "a negative range",
            variant(&base, "[time]", "[contact]\nrange = -1e-5\n\n[time]"),
            "contact.range",
        ),
        (
            "a zero strength",
            variant(&base, "[time]", "[contact]\nstrength = 0.0\n\n[time]"),
            "contact.strength",
        ),
        (
            "an unknown model",
            variant(&base, "[time]", "[contact]\nmodel = \"morse\"\n\n[time]"),
            "contact.model",
        ),
        (
            "a string range",
            variant(&base, "[time]", "[contact]\nrange = \"one cell\"\n\n[time]"),
            "contact.range",
        ),
    ];
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("malformed_trains");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let run_dir = dir.join("run");
    for (k, (what, text, key)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad_{k:02}.toml"));
        std::fs::write(&path, text).unwrap();
        for sub in ["check", "run"] {
            let mut command = Command::new(env!("CARGO_BIN_EXE_capsule"));
            command.arg(sub).arg(&path);
            if sub == "run" {
                command.arg("--out").arg(&run_dir);
            }
            let o = command.output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{sub} {what}: {:?}\n{err}",
                o.status
            );
            assert!(err.contains(key), "{sub} {what}: `{key}` not named:\n{err}");
            assert!(
                err.contains(path.to_str().unwrap()),
                "{sub} {what}: no file:\n{err}"
            );
            assert!(!err.contains("panicked"), "{sub} {what}: a panic\n{err}");
        }
    }
}
