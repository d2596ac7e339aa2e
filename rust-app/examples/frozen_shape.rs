//! The immersed boundary against the sharp fluid on one frozen membrane: where, along the
//! membrane, the coupled run's residual error comes from (docs/STUDIES.md §3, "A frozen
//! shape in the throat").
//!
//! A membrane snapshot (`membrane_NNNNNN.csv` of a run: positions and the Eq. 18 nodal
//! forces) is handed to both fluids for one quasi-steady Stokes solve each: the case's own
//! fluid (the immersed boundary, with its kink correction when the case asks for one, as the
//! coupler adds it) and the sharp fluid (`--fluid sharp`, no transfer) on the same mesh. Printed
//! per snapshot: the two inlet pressures and their relative difference (the part of the
//! coupled run's ΔP error that is not in the shape), and the membrane velocity's error split
//! into its tangential and normal parts, as RMS over the nodes whose normal is along y (the
//! capsule's sides), along x (its ends) and the others, in units of the sharp velocity's RMS.
//!
//! `cargo run --release -p capsule --example frozen_shape -- IB_CASE SHARP_CASE CSV...`
//! (the two cases differ only in `coupling.kink_correction`, the sharp one "none").
//! `--kink-field SMOOTHING,INNER,WIDTH[,LEVELS,DEPTH]` (the polar frame) or
//! `--kink-field normal:SMOOTHING,BAND[,DECAY]` (the membrane's frame; DECAY 0 turns the
//! heat-kernel decay off) hands the tangential load to the Rust fluid's kink field instead (`capsule_fluid::transfer::kink_field::KinkSettings`; the IB
//! case then without the local correction).

use capsule::fluids::rust_fem::RustFem;
use capsule::fluids::sharp::SharpStokes;
use capsule::run::kink_correction;
use capsule_case::case::Case;
use capsule_coupling::fluid::FluidSolver;
use capsule_fluid::transfer::kink_field::{KinkFrame, KinkSettings};
use capsule_membrane::MembraneSet;
use nalgebra::Vector2;

fn read_snapshot(path: &str) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("error: {path}: {e}");
        std::process::exit(2)
    });
    let (mut x, mut f) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
        if v.len() < 4 {
            eprintln!(
                "error: {path}:{}: expected x_m,y_m,fx_n_per_m,fy_n_per_m,...",
                i + 1
            );
            std::process::exit(2);
        }
        x.push(Vector2::new(v[0], v[1]));
        f.push(Vector2::new(v[2], v[3]));
    }
    (x, f)
}

/// The value, or the error named with what was being done, and exit code 2.
fn or_exit<T, E: std::fmt::Display>(r: Result<T, E>, what: &str) -> T {
    r.unwrap_or_else(|e| {
        eprintln!("error: {what}: {e}");
        std::process::exit(2)
    })
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    // `--nodes`: print every node instead (x, y, n_x, n_y, U_sharp·τ, e·τ, e·n, the
    // correction's part along τ).
    let nodes = args.iter().any(|a| a == "--nodes");
    args.retain(|a| a != "--nodes");
    let kink = args.iter().position(|a| a == "--kink-field").map(|i| {
        let spec = args.get(i + 1).cloned().unwrap_or_default();
        args.drain(i..(i + 2).min(args.len()));
        let (normal, numbers) = match spec.strip_prefix("normal:") {
            Some(rest) => (true, rest.to_string()),
            None => (false, spec.clone()),
        };
        let v: Vec<f64> = numbers
            .split(',')
            .map(|x| {
                x.parse().unwrap_or_else(|_| {
                    eprintln!("error: --kink-field {spec:?}: expected SMOOTHING,INNER,WIDTH[,LEVELS,DEPTH] or normal:SMOOTHING,BAND[,DECAY]");
                    std::process::exit(2)
                })
            })
            .collect();
        if normal {
            if v.len() != 2 && v.len() != 3 {
                eprintln!("error: --kink-field {spec:?}: expected normal:SMOOTHING,BAND[,DECAY]");
                std::process::exit(2);
            }
            return KinkSettings {
                smoothing: v[0],
                frame: KinkFrame::Normal {
                    band: v[1],
                    decay: v.get(2).is_none_or(|&d| d != 0.0),
                },
                ..KinkSettings::default()
            };
        }
        if v.len() != 3 && v.len() != 5 {
            eprintln!("error: --kink-field {spec:?}: expected 3 or 5 numbers");
            std::process::exit(2);
        }
        KinkSettings {
            smoothing: v[0],
            inner: v[1],
            width: v[2],
            levels: v.get(3).map_or(1, |&l| l as usize),
            depth: v.get(4).copied().unwrap_or(3.0),
            ..KinkSettings::default()
        }
    });
    if args.len() < 3 {
        eprintln!("usage: frozen_shape IB_CASE SHARP_CASE CSV...");
        std::process::exit(2);
    }
    let load = |p: &str| {
        Case::from_file(p).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        })
    };
    let (ib_case, sharp_case) = (load(&args[0]), load(&args[1]));
    let mut ib = or_exit(
        RustFem::new(&ib_case),
        "the immersed-boundary case's Rust fluid",
    );
    let mut sharp = or_exit(SharpStokes::new(&sharp_case), "the sharp case's fluid");
    or_exit(ib.initialise(), "initialising the Rust fluid");
    ib.solver_mut().kink_transfer = kink;
    let (membrane, _) = MembraneSet::from_case(&ib_case);
    let correction = kink_correction(&ib_case, &membrane);
    let dt = ib_case.time.dt;
    println!("snapshot: ΔP ib, ΔP sharp (Pa), rel diff; RMS error / RMS |U_sharp|: tangential, normal on sides (|n_y|>0.9, nodes), ends (|n_x|>0.9), others");
    for path in &args[2..] {
        let (x, f) = read_snapshot(path);
        let a = or_exit(ib.solve_step(dt, &x, &f), path);
        let b = or_exit(sharp.solve_step(dt, &x, &f), path);
        let mut u = a.velocities.clone();
        if let Some(c) = &correction {
            c.correct(&x, &f, &mut u);
        }
        let n = x.len();
        let scale = (b.velocities.iter().map(|v| v.norm_squared()).sum::<f64>() / n as f64).sqrt();
        // [tangential², normal², count] per region.
        let mut sums = [[0.0; 3]; 3];
        for k in 1..n - 1 {
            let t = (x[k + 1] - x[k - 1]).normalize();
            let nn = Vector2::new(t.y, -t.x);
            let e = u[k] - b.velocities[k];
            if nodes {
                println!(
                    "{k},{:.9e},{:.9e},{:.6},{:.6},{:.9e},{:.9e},{:.9e},{:.9e}",
                    x[k].x,
                    x[k].y,
                    nn.x,
                    nn.y,
                    b.velocities[k].dot(&t),
                    e.dot(&t),
                    e.dot(&nn),
                    (u[k] - a.velocities[k]).dot(&t)
                );
            }
            let region = if nn.y.abs() > 0.9 {
                0
            } else if nn.x.abs() > 0.9 {
                1
            } else {
                2
            };
            sums[region][0] += e.dot(&t).powi(2);
            sums[region][1] += e.dot(&nn).powi(2);
            sums[region][2] += 1.0;
        }
        let cell = |s: [f64; 3]| {
            let m = s[2].max(1.0);
            format!(
                "{:.3e} {:.3e} ({})",
                (s[0] / m).sqrt() / scale,
                (s[1] / m).sqrt() / scale,
                s[2]
            )
        };
        println!(
            "{path}: {:.6} {:.6} {:+.4e}; sides {}; ends {}; others {}",
            a.inlet_pressure,
            b.inlet_pressure,
            a.inlet_pressure / b.inlet_pressure - 1.0,
            cell(sums[0]),
            cell(sums[1]),
            cell(sums[2])
        );
    }
}
