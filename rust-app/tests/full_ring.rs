//! A capsule in the full channel (`channel.domain = "full"`: a closed membrane ring of
//! `2(points − 1)` nodes, the wall on both sides), with the Rust fluid:
//!
//! - (a) on the axis, on the mirrored mesh, it gives the half channel's ΔP(t), peak, area,
//!   front, rear, largest tension and node positions to 1e-8 relative (the coupling converged
//!   tightly, 1e-10, so that the iterations' paths — the full ring weighs the axis nodes
//!   differently in its norms — do not show);
//! - (b) its lower half stays the mirror image of its upper half to round-off;
//! - (c) a capsule off the axis is refused in the half channel and through either wall (exit
//!   2, key named), taken by `"auto"` into the full channel with the reason said, and runs:
//!   its centroid starts at `centre_y`, the per-capsule columns carry it, the VTK polyline is
//!   closed;
//! - (d) the off-axis scene's capsule below the axis runs as the one above mirrored (ΔP to
//!   1e-10, centroid y opposite), and both drift towards the axis.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("capsule-full-ring-{}-{name}", std::process::id()));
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

fn run(case: &Path, out: &Path) {
    let o = capsule(&[
        "run",
        case.to_str().unwrap(),
        "--fluid",
        "rust",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The CI-sized Fig. 3 (81×9 cells, 80 points) to `end`, coupled to 1e-10, in `domain`.
fn ci_case(dir: &Path, name: &str, domain: &str, end: f64, capsule_extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
    let text = text
        .replace(
            "length = 4.5e-3                # m, L\n",
            &format!("length = 4.5e-3\ndomain = \"{domain}\"\n"),
        )
        .replace(
            "end = 0.03                     # s: 30 steps",
            &format!("end = {end}"),
        )
        .replace(
            "centre_x = 0.75e-3             # m, L/6\n",
            &format!("centre_x = 0.75e-3\n{capsule_extra}"),
        )
        .replace("fields_every = 10", "fields_every = 0")
        + "\n[coupling]\ntolerance = 1.0e-10\nmax_iterations = 200\n";
    assert!(
        text.contains(&format!("domain = \"{domain}\"")) && text.contains(&format!("end = {end}"))
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `timeseries.csv` as (header, rows of numbers).
fn series(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(s: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let k =
        s.0.iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no {name}"));
    s.1.iter().map(|r| r[k]).collect()
}

fn snapshot(dir: &Path, step: usize) -> Vec<[f64; 2]> {
    let text =
        std::fs::read_to_string(dir.join(format!("membrane/membrane_{step:06}.csv"))).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').take(2).map(|v| v.parse().unwrap()).collect();
            [v[0], v[1]]
        })
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn on_the_axis_the_full_channel_gives_the_half_channels_run_and_stays_mirror_symmetric() {
    let dir = tmp("axis");
    let end = 0.035;
    let (half, full) = (
        ci_case(&dir, "half", "half", end, ""),
        ci_case(&dir, "full", "full", end, ""),
    );
    let (out_h, out_f) = (dir.join("run_half"), dir.join("run_full"));
    run(&half, &out_h);
    run(&full, &out_f);
    let (sh, sf) = (series(&out_h), series(&out_f));
    assert_eq!(sh.1.len(), 36);
    assert_eq!(sf.1.len(), 36);
    // The full run carries the per-capsule columns (its centroid's y), the half one not.
    assert!(sf.0.iter().any(|h| h == "c1_centroid_y_m"));
    assert!(!sh.0.iter().any(|h| h == "c1_centroid_y_m"));
    let mut worst = 0.0f64;
    for name in [
        "inlet_pressure_pa",
        "area_m2",
        "perimeter_m",
        "front_x_m",
        "rear_x_m",
        "max_tension_pa",
    ] {
        let (a, b) = (column(&sh, name), column(&sf, name));
        for (k, (a, b)) in a.iter().zip(&b).enumerate() {
            if *a == 0.0 {
                assert_eq!(*b, 0.0, "{name} row {k}");
                continue;
            }
            let d = rel(*b, *a);
            worst = worst.max(d);
            assert!(d <= 1e-8, "{name} row {k}: half {a:e}, full {b:e} ({d:e})");
        }
    }
    let (jh, jf) = (summary(&out_h), summary(&out_f));
    assert_eq!(
        (&jf["domain"], &jh["domain"]),
        (&"full".into(), &"half".into())
    );
    for key in [
        "single_phase_pressure_pa",
        "peak_pressure_pa",
        "peak_time_s",
    ] {
        let (a, b) = (jh[key].as_f64().unwrap(), jf[key].as_f64().unwrap());
        assert!(rel(b, a) <= 1e-8, "{key}: half {a:e}, full {b:e}");
    }
    // The centroid stays on the axis.
    let cy = column(&sf, "c1_centroid_y_m");
    let a = 1.63 * 0.215e-3;
    assert!(cy.iter().all(|y| y.abs() < 1e-12 * a), "{cy:?}");

    // Positions: the ring's upper half is the half ring, its lower half the mirror image.
    let (xh, xf) = (snapshot(&out_h, 35), snapshot(&out_f, 35));
    let n = xh.len();
    assert_eq!((n, xf.len()), (80, 2 * (80 - 1)));
    let (mut position, mut mirror) = (0.0f64, 0.0f64);
    for k in 0..n {
        for c in 0..2 {
            position = position.max((xf[k][c] - xh[k][c]).abs() / a);
        }
    }
    for k in 1..n - 1 {
        let (p, q) = (xf[k], xf[2 * (n - 1) - k]);
        mirror = mirror.max(((p[0] - q[0]).abs()).max((p[1] + q[1]).abs()) / a);
    }
    mirror = mirror.max(xf[0][1].abs() / a).max(xf[n - 1][1].abs() / a);
    assert!(
        position <= 1e-8,
        "positions differ by {position:e} of the radius"
    );
    assert!(
        mirror <= 1e-12,
        "mirror symmetry broken by {mirror:e} of the radius"
    );
    eprintln!(
        "full vs half: largest relative difference {worst:.2e} (series), positions \
         {position:.2e} a; mirror symmetry {mirror:.2e} a"
    );
}

fn check(case: &Path) -> std::process::Output {
    capsule(&["check", case.to_str().unwrap()])
}

#[test]
fn a_capsule_off_the_axis_is_refused_in_the_half_channel_and_through_the_walls() {
    let dir = tmp("refusals");
    // ā = 1 (a = 0.215 mm) at x = 0.75 mm, where H = 0.429 mm.
    let small = "radius_ratio = 1.0\n";
    let base = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml"))
        .unwrap()
        .replace(
            "radius_ratio = 1.63            # ā, a = 0.35045 mm\n",
            small,
        );
    let variant = |name: &str, channel: &str, centre_y: &str| {
        let text = base
            .replace(
                "length = 4.5e-3                # m, L\n",
                &format!("length = 4.5e-3\n{channel}"),
            )
            .replace(
                "centre_x = 0.75e-3             # m, L/6\n",
                &format!("centre_x = 0.75e-3\ncentre_y = {centre_y}\n"),
            );
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    };
    for (name, channel, y, key, value, why) in [
        (
            "half",
            "domain = \"half\"\n",
            "0.1e-3",
            "capsule.centre_y",
            "1e-4",
            "full channel",
        ),
        (
            "upper",
            "",
            "0.25e-3",
            "capsule.centre_y",
            "2.5e-4",
            "inside the channel",
        ),
        (
            "lower",
            "domain = \"full\"\n",
            "-0.25e-3",
            "capsule.centre_y",
            "-2.5e-4",
            "inside the channel",
        ),
        (
            "near",
            "",
            "0.212e-3",
            "capsule.centre_y",
            "2.12e-4",
            "nearer wall",
        ),
        ("nan", "", "nan", "capsule.centre_y", "NaN", "finite"),
    ] {
        let o = check(&variant(name, channel, y));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(&format!("{name}.toml")), "{name}: {err}");
        assert!(err.contains(&format!("`{key}` = {value}")), "{name}: {err}");
        assert!(err.contains(why), "{name}: {err}");
    }
    // Accepted off the axis, by "auto" into the full channel, saying why.
    let o = capsule(&[
        "check",
        variant("auto", "", "-0.1e-3").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["derived"]["domain"], "full");
    let why = json["derived"]["domain_reason"].as_str().unwrap();
    assert!(why.contains("off the axis (centre_y = -1e-4 m)"), "{why}");
}

#[test]
fn an_off_axis_capsule_runs_in_the_full_channel_with_its_centroid_off_the_axis() {
    let dir = tmp("off");
    let case = ci_case(&dir, "off", "auto", 0.005, "centre_y = -0.05e-3\n").to_path_buf();
    let text = std::fs::read_to_string(&case).unwrap().replace(
        "radius_ratio = 1.63            # ā, a = 0.35045 mm\n",
        "radius_ratio = 1.0\n",
    );
    std::fs::write(&case, text).unwrap();
    let out = dir.join("run");
    run(&case, &out);
    let s = series(&out);
    assert_eq!(s.1.len(), 6);
    let cy = column(&s, "c1_centroid_y_m");
    assert!(rel(cy[0], -0.05e-3) < 1e-12, "{}", cy[0]);
    assert!(cy.iter().all(|y| (y + 0.05e-3).abs() < 1e-6), "{cy:?}");
    let j = summary(&out);
    assert_eq!(j["complete"], true);
    assert_eq!(j["domain"], "full");
    assert!(j["domain_reason"]
        .as_str()
        .unwrap()
        .contains("off the axis"));
    assert!(rel(j["capsules"][0]["centroid_y_m"].as_f64().unwrap(), cy[5]) < 1e-12);
    let x = snapshot(&out, 5);
    assert_eq!(x.len(), 158);
    // The closed ring's polyline ends where it starts.
    let vtk = std::fs::read_to_string(out.join("membrane/membrane_000005.vtk")).unwrap();
    assert!(
        vtk.contains("LINES 1 160\n159 0 1 2 "),
        "{}",
        &vtk[..300.min(vtk.len())]
    );
    assert!(vtk.contains(" 157 0\n"));
}

/// `cases/scenes/off_axis.toml` to `end`, the capsule at `centre_y`, written to `dir`.
fn off_axis_scene(dir: &Path, name: &str, centre_y: &str, end: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo("cases/scenes/off_axis.toml")).unwrap();
    let text = text
        .replace(
            "centre_y = 0.15e-3             # m: 0.3·Hs above the axis",
            &format!("centre_y = {centre_y}"),
        )
        .replace(
            "end = 2.0                      # s: through the throat (x = 2.25 mm) and on to x ≈ 4.1 mm",
            &format!("end = {end}"),
        )
        .replace("snapshots_every = 50", "snapshots_every = 100");
    assert!(
        text.contains(&format!("centre_y = {centre_y}\n"))
            && text.contains(&format!("end = {end}\n"))
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn an_off_axis_capsule_drifts_to_the_axis_and_its_mirror_image_does_the_mirror_image() {
    // The off-axis scene's first 0.2 s (the capsule 0.3·Hs above the axis, and below it): the
    // full mesh is its own mirror image, so the run below is the run above mirrored (ΔP the
    // same, the centroid's y opposite) — nothing assumes y ≥ 0 — and both centroids move
    // towards the axis (the scene: −10.6 % of |y| by 0.2 s, docs/SCENES.md).
    let dir = tmp("mirror");
    let (up, down) = (
        off_axis_scene(&dir, "up", "0.15e-3", "0.2"),
        off_axis_scene(&dir, "down", "-0.15e-3", "0.2"),
    );
    let (out_u, out_d) = (dir.join("run_up"), dir.join("run_down"));
    run(&up, &out_u);
    run(&down, &out_d);
    let (su, sd) = (series(&out_u), series(&out_d));
    assert_eq!(su.1.len(), 201);
    let (pu, pd) = (
        column(&su, "inlet_pressure_pa"),
        column(&sd, "inlet_pressure_pa"),
    );
    let (yu, yd) = (
        column(&su, "c1_centroid_y_m"),
        column(&sd, "c1_centroid_y_m"),
    );
    let a = 1.2 * 0.215e-3;
    let mut worst = (0.0f64, 0.0f64);
    for k in 1..pu.len() {
        worst.0 = worst.0.max(rel(pd[k], pu[k]));
        worst.1 = worst.1.max((yu[k] + yd[k]).abs() / a);
    }
    assert!(worst.0 <= 1e-10, "ΔP below vs above: {:e}", worst.0);
    assert!(
        worst.1 <= 1e-10,
        "centroid y not mirrored: {:e} of the radius",
        worst.1
    );
    // Towards the axis, every 20 steps, and by more than 5 % of the offset by 0.2 s.
    for k in (20..yu.len()).step_by(20) {
        assert!(
            yu[k] < yu[k - 20],
            "step {k}: y = {:e} after {:e}",
            yu[k],
            yu[k - 20]
        );
    }
    assert!(yu[200] < 0.95 * yu[0], "|y| {:e} → {:e}", yu[0], yu[200]);
    eprintln!(
        "mirror: ΔP {:.1e}, y {:.1e} a; |y| {:.4e} → {:.4e} m",
        worst.0, worst.1, yu[0], yu[200]
    );
}
