//! Runs with several capsules: one capsule as `[[capsule]]` runs bit for bit as the
//! `[capsule]` table; two capsules' per-capsule columns and summaries are each capsule's own
//! (area and centroid of its pre-inflated polygon, the global columns their sum, the foremost
//! front, the rearmost rear); two capsules driven into each other by a fluid stand-in never
//! cross with the repulsion, and without it the run stops with the named crossing error,
//! leaving readable outputs; a train restarted from a checkpoint reproduces the uninterrupted
//! run bit for bit.

use capsule::run::{run_case, RunError};
use capsule_case::case::Case;
use capsule_coupling::fluid::{FluidError, FluidSolver, StepResult};
use nalgebra::Vector2;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "capsule-run-capsules-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(case: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_capsule"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--fluid",
            "rust",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `timeseries.csv` without its `step_wall_s` column (the one that differs between runs).
fn series(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let wall = header.iter().position(|h| h == "step_wall_s").unwrap();
    let rows = lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| *k != wall)
                .map(|(_, v)| v.to_string())
                .collect()
        })
        .collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    // `rows` lack step_wall_s: shift the columns after it.
    let wall = header.iter().position(|h| h == "step_wall_s").unwrap();
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    let k = if k > wall { k - 1 } else { k };
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

#[test]
fn one_capsule_as_an_array_of_tables_runs_bit_for_bit_as_the_table() {
    let dir = tmp("one");
    let table = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
    assert!(table.contains("\n[capsule]\n"));
    let array = table.replace("\n[capsule]\n", "\n[[capsule]]\n");
    let (a, b) = (dir.join("table.toml"), dir.join("array.toml"));
    std::fs::write(&a, &table).unwrap();
    std::fs::write(&b, &array).unwrap();
    run(&a, &dir.join("table"));
    run(&b, &dir.join("array"));
    assert_eq!(series(&dir.join("table")), series(&dir.join("array")));
    for step in [0, 5, 30] {
        let f = format!("membrane/membrane_{step:06}.csv");
        let (x, y) = (
            std::fs::read_to_string(dir.join("table").join(&f)).unwrap(),
            std::fs::read_to_string(dir.join("array").join(&f)).unwrap(),
        );
        assert_eq!(x, y, "{f}");
    }
    let summary = |d: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(d).join("summary.json")).unwrap())
            .unwrap()
    };
    let (s, t) = (summary("table"), summary("array"));
    for key in [
        "peak_pressure_pa",
        "area_drift",
        "capsules",
        "single_phase_pressure_pa",
    ] {
        assert_eq!(s[key], t[key], "{key}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_capsules_report_each_its_own_area_centroid_front_and_rear() {
    let dir = tmp("two");
    let text = std::fs::read_to_string(repo("cases/scenes/train.toml"))
        .unwrap()
        .replace("end = 1.0 ", "end = 0.01")
        .replace("snapshots_every = 50", "snapshots_every = 5");
    // Two capsules: drop the third table.
    let cut = text.rfind("[[capsule]]").unwrap();
    let time = text.find("[time]").unwrap();
    let text = format!("{}{}", &text[..cut], &text[time..]);
    let path = dir.join("two.toml");
    std::fs::write(&path, &text).unwrap();
    let case = Case::from_file(&path).unwrap();
    assert_eq!(case.capsules.len(), 2);
    run(&path, &dir.join("run"));
    let (header, rows) = series(&dir.join("run"));
    assert_eq!(rows.len(), 11);
    let col = |n: &str| column(&header, &rows, n);
    for (k, c) in case.capsules.iter().enumerate() {
        let p = |q: &str| format!("c{}_{q}", k + 1);
        // The pre-inflated polygon of 2(N−1) sides of circumradius a.
        let sides = 2.0 * (c.points - 1) as f64;
        let area = 0.5 * sides * c.radius * c.radius * (2.0 * std::f64::consts::PI / sides).sin();
        let a0 = col(&p("area_m2"))[0];
        assert!(
            (a0 - area).abs() < 1e-13 * area,
            "capsule {k}: {a0:e} vs {area:e}"
        );
        let x0 = col(&p("centroid_x_m"))[0];
        assert!((x0 - c.centre_x).abs() < 1e-15, "capsule {k}: {x0:e}");
        assert_eq!(col(&p("front_x_m"))[0], c.centre_x + c.radius);
        assert!((col(&p("rear_x_m"))[0] - (c.centre_x - c.radius)).abs() < 1e-18);
        // each moves downstream with the flow, keeping its area
        let xs = col(&p("centroid_x_m"));
        assert!(xs[10] > xs[0] + 5e-6, "{xs:?}");
        let areas = col(&p("area_m2"));
        assert!((areas[10] / areas[0] - 1.0).abs() < 1e-4);
    }
    for (r, _) in rows.iter().enumerate() {
        let total = col("c1_area_m2")[r] + col("c2_area_m2")[r];
        assert_eq!(col("area_m2")[r], total);
        assert_eq!(col("front_x_m")[r], col("c2_front_x_m")[r]);
        assert_eq!(col("rear_x_m")[r], col("c1_rear_x_m")[r]);
        let t = col("c1_max_tension_pa")[r].max(col("c2_max_tension_pa")[r]);
        assert_eq!(col("max_tension_pa")[r], t);
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let caps = s["capsules"].as_array().unwrap();
    assert_eq!(caps.len(), 2);
    for (k, c) in caps.iter().enumerate() {
        assert_eq!(c["capsule"], k + 1);
        assert_eq!(
            c["initial_area_m2"].as_f64().unwrap(),
            col(&format!("c{}_area_m2", k + 1))[0]
        );
        assert_eq!(
            c["centroid_x_m"].as_f64().unwrap(),
            col(&format!("c{}_centroid_x_m", k + 1))[10]
        );
        // a straight channel has no throat: no passage
        assert_eq!(c["passages"].as_array().unwrap().len(), 0);
    }
    // the snapshot says which capsule each node is on, and its VTK has one line per capsule
    let snap = std::fs::read_to_string(dir.join("run/membrane/membrane_000010.csv")).unwrap();
    assert!(snap.starts_with("x_m,y_m,fx_n_per_m,fy_n_per_m,tension_pa,capsule\n"));
    assert_eq!(snap.lines().filter(|l| l.ends_with(",2")).count(), 60);
    let vtk = std::fs::read_to_string(dir.join("run/membrane/membrane_000010.vtk")).unwrap();
    assert!(vtk.contains("LINES 2 122\n"), "{vtk}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A stand-in for the fluid: each node moves with the drive of its capsule (capsule 1
/// downstream, capsule 2 upstream, `speed`) plus `mobility × force` (a local drag), and the
/// inlet pressure is constant.
struct Drive {
    first_ring: usize,
    speed: f64,
    mobility: f64,
}

impl FluidSolver for Drive {
    fn name(&self) -> String {
        "drive".into()
    }
    fn initialise(&mut self) -> Result<(), FluidError> {
        Ok(())
    }
    fn solve_step(
        &mut self,
        _dt: f64,
        _x: &[Vector2<f64>],
        f: &[Vector2<f64>],
    ) -> Result<StepResult, FluidError> {
        let velocities = f
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let u = if i < self.first_ring {
                    self.speed
                } else {
                    -self.speed
                };
                Vector2::new(u, 0.0) + f * self.mobility
            })
            .collect();
        Ok(StepResult {
            velocities,
            inlet_pressure: 0.1,
        })
    }
    fn commit(&mut self) -> Result<(), FluidError> {
        Ok(())
    }
    fn rewind(&mut self) -> Result<(), FluidError> {
        Ok(())
    }
    fn single_phase_pressure(&mut self) -> Result<f64, FluidError> {
        Ok(0.1)
    }
    fn write_fields(&mut self, _: &Path, _: usize, _: f64) -> Result<(), FluidError> {
        Ok(())
    }
}

/// The CI train with an 80 µm gap (beyond the 55.6 µm range), the capsules unstressed (α = 0:
/// a drag does not hold a pre-stressed ring's area) with `contact` appended, driven into each
/// other for 500 steps (0.2 µm closer a step).
fn driven(contact: &str, dir: &Path) -> (Case, Drive) {
    let text = std::fs::read_to_string(repo("cases/ci/train.toml"))
        .unwrap()
        .replace(
            "capillary_number = 0.06\n",
            "capillary_number = 0.06\npre_inflation = 0.0\n",
        )
        .replace("centre_x = 1.43e-3", "centre_x = 1.48e-3")
        .replace("end = 0.03 ", "end = 0.5  ")
        .replace("[time]", &format!("{contact}\n[time]"));
    let path = dir.join("driven.toml");
    std::fs::write(&path, text).unwrap();
    let mut case = Case::from_file(&path).unwrap();
    case.output.dir = dir.join("run");
    let c = case.contact.unwrap();
    // The drive on a whole ring (40 nodes), 40 ζU, is 30 % of the largest pair force k·d.
    let speed = 1e-4;
    let drag = 40.0 * speed / (0.3 * c.strength * c.range);
    let drive = Drive {
        first_ring: 40,
        speed,
        mobility: drag,
    };
    (case, drive)
}

#[test]
fn driven_capsules_never_cross_with_the_repulsion_and_stop_the_run_without() {
    let dir = tmp("driven");
    let (case, mut fluid) = driven("", &dir);
    let out = dir.join("repelled");
    let summary = run_case(&case, &mut fluid, &out, false).expect("no crossing with the repulsion");
    assert!(summary.complete);
    let (header, rows) = series(&out);
    let gap: Vec<f64> = column(&header, &rows, "c2_rear_x_m")
        .iter()
        .zip(column(&header, &rows, "c1_front_x_m"))
        .map(|(r, f)| r - f)
        .collect();
    let smallest = gap.iter().copied().fold(f64::INFINITY, f64::min);
    // driven 500 × 2e-7 m = 100 µm closer: without the repulsion they would overlap; with it
    // they stop inside the range, clear of each other
    assert!((gap[0] - 80e-6).abs() < 1e-9, "{}", gap[0]);
    assert!(
        smallest > 0.0 && smallest < case.contact.unwrap().range,
        "{smallest:e}"
    );
    assert!(summary.steps == 500);

    let (case, mut fluid) = driven("[contact]\nmodel = \"none\"\n", &dir);
    let out = dir.join("crossed");
    let err = run_case(&case, &mut fluid, &out, false).expect_err("they cross");
    let RunError::Crossed {
        step,
        first,
        second,
        point,
        ..
    } = &err
    else {
        panic!("{err}");
    };
    assert_eq!((*first, *second), (1, 2));
    assert!(
        err.to_string()
            .contains("membranes crossed: capsules 1 and 2"),
        "{err}"
    );
    // at 2e-7 m a step, closing 80 µm: about step 400
    assert!((390..=460).contains(step), "{step}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], false);
    assert_eq!(s["error_kind"], "membrane");
    assert!(s["error"].as_str().unwrap().contains("membranes crossed"));
    assert_eq!(s["error_point_m"][0].as_f64().unwrap(), point[0]);
    // the rows up to the step before the crossing are there and readable
    let (_, rows) = series(&out);
    assert_eq!(rows.len(), *step);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_train_restarted_from_its_checkpoint_reproduces_the_uninterrupted_run() {
    let dir = tmp("restart");
    let text = std::fs::read_to_string(repo("cases/ci/train.toml"))
        .unwrap()
        .replace(
            "snapshots_every = 5",
            "snapshots_every = 5\ncheckpoint_every = 5",
        );
    let case = dir.join("train.toml");
    std::fs::write(&case, text).unwrap();
    let (full, part) = (dir.join("full"), dir.join("part"));
    let capsule = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_capsule"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let c = case.to_str().unwrap();
    capsule(&[
        "run",
        c,
        "--fluid",
        "rust",
        "--out",
        full.to_str().unwrap(),
        "--quiet",
    ]);
    capsule(&[
        "run",
        c,
        "--fluid",
        "rust",
        "--out",
        part.to_str().unwrap(),
        "--quiet",
        "--stop-after",
        "17",
    ]);
    capsule(&[
        "run",
        c,
        "--fluid",
        "rust",
        "--restart",
        part.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(series(&full), series(&part));
    for step in [20, 30] {
        let f = format!("membrane/membrane_{step:06}.csv");
        assert_eq!(
            std::fs::read_to_string(full.join(&f)).unwrap(),
            std::fs::read_to_string(part.join(&f)).unwrap(),
            "{f}"
        );
    }
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    assert_eq!(summary(&full)["capsules"], summary(&part)["capsules"]);
    assert_eq!(summary(&part)["complete"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn each_capsule_passage_through_the_throat_is_timed_from_its_own_front_and_rear() {
    use capsule_coupling::fluid::fake::{FakeFluid, FakeFluidParams};
    let dir = tmp("passages");
    // Two small capsules (a = 0.5·H0) carried rigidly at U through the paper's channel
    // (throat at L/2 = 2.25 mm), never near the wall: a constant fake pressure.
    let text = "[mesh]\nnx = 81\nny = 9\n[fluid]\ndensity = 1000.0\nviscosity = 1e-3\n\
                [flow]\nreynolds = 1.0\ninitial = \"steady\"\n\
                [[capsule]]\nradius_ratio = 0.5\ncapillary_number = 0.06\npoints = 30\ncentre_x = 0.75e-3\n\
                [[capsule]]\nradius_ratio = 0.5\ncapillary_number = 0.06\npoints = 30\ncentre_x = 1.25e-3\n\
                [time]\ndt = 1e-3\nend = 0.4\n[output]\nfields_every = 0\nsnapshots_every = 0\n";
    let path = dir.join("passages.toml");
    std::fs::write(&path, text).unwrap();
    let case = Case::from_file(&path).unwrap();
    let u = 5e-3;
    let mut fluid = FakeFluid::new(FakeFluidParams {
        translation: Vector2::new(u, 0.0),
        mobility: 0.0,
        single_phase_pressure: 0.25,
        pressure_per_force: 1e3,
        startup: None,
    });
    let s = run_case(&case, &mut fluid, &dir.join("run"), false).unwrap();
    let xt = 2.25e-3;
    for (k, c) in case.capsules.iter().enumerate() {
        let p = &s.capsules[k].passages;
        assert_eq!(p.len(), 1, "capsule {k}: {p:?}");
        assert_eq!(p[0].throat_x_m, xt);
        // The first step at which the front has reached the throat, the first at which the
        // rear has passed it.
        let enter = (xt - c.centre_x - c.radius) / u;
        let leave = (xt - c.centre_x + c.radius) / u;
        let (te, tl) = (p[0].entered_t_s, p[0].left_t_s.unwrap());
        assert!(
            te >= enter - 1e-9 && te < enter + 1e-3 + 1e-9,
            "capsule {k}: {te} vs {enter}"
        );
        assert!(
            tl >= leave - 1e-9 && tl < leave + 1e-3 + 1e-9,
            "capsule {k}: {tl} vs {leave}"
        );
        let peak = p[0].peak_pressure_pa.unwrap();
        assert!((peak - s.peak_pressure_pa.unwrap()).abs() < 1e-12, "{peak}");
        let t_peak = p[0].peak_time_s.unwrap();
        assert!(t_peak >= te && t_peak < tl);
    }
    // the rear capsule enters after the front one has
    assert!(s.capsules[0].passages[0].entered_t_s > s.capsules[1].passages[0].entered_t_s + 0.09);
    let _ = std::fs::remove_dir_all(&dir);
}
