//! Benchmark of the Rust fluid on the paper's 27×243 seed mesh (both discretisations), every
//! figure a median of 5 on one core:
//! - the unsteady Stokes operator (dt = 1e-3): assembly, then for the two elimination orders
//!   of [`capsule_fluid::ordering`] side by side — every pressure after all its cells'
//!   velocities (old) and the P1disc slopes after `SLOPES_AFTER` velocities (new; the same
//!   order for Q2–Q1) — the `LDLᵀ` factor entries, symbolic and numeric factorisation, one
//!   back-solve without refinement and its relative residual, and the checked solve;
//! - the semi-implicit `inertia = full` operator (Oseen, w = the steady Stokes flow): numeric
//!   LU (symbolic part reused) and one back-solve;
//! - point spreading + sampling of 238 points, and trial steps: `unsteady` (factor cached),
//!   `full` first trial of a step (assembly + LU + solve) and further trials (one solve).
//!
//! `cargo run --release -p capsule-fluid --example bench_fluid [-- NX NY]` (default 243 27)

use capsule_case::case::{Inertia, MeshSpec, Sampling, Spreading, TimeScheme, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::assembly::{Convection, OperatorSpec};
use capsule_fluid::linear::{Factorised, Symbolic};
use capsule_fluid::ordering::{saddle_point_order_with, SLOPES_AFTER};
use capsule_fluid::points::PointSet;
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use std::time::Instant;

fn median<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..5 {
        let t = Instant::now();
        let out = f();
        times.push(t.elapsed().as_secs_f64());
        last = Some(out);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (times[2], last.unwrap())
}

fn settings(pressure: PressureSpace, inertia: Inertia) -> FluidSettings {
    FluidSettings {
        density: 1000.0,
        viscosity: 1e-3,
        pressure,
        viscous_form: ViscousForm::Gradient,
        inertia,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: 1e-3,
        newton: NewtonSettings::default(),
        sampling: Sampling::Basis,
        stream_spline: capsule_case::case::StreamSpline::Interpolating,
        spreading: Spreading::Adjoint,
    }
}

fn main() {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    // `bench_fluid [NX NY]`: the paper's 243×27 by default.
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("NX NY: two cell counts"))
        .collect();
    let (nx, ny) = match args[..] {
        [nx, ny] => (nx, ny),
        _ => (243, 27),
    };
    let mesh = QuadMesh::channel(&channel, &MeshSpec { nx, ny });
    println!("{nx}×{ny} seed mesh, dt = 1e-3, medians of 5 (one core)");
    // 238 points on a half circle (radius 0.35045 mm at x = 0.75 mm).
    let pts: Vec<[f64; 2]> = (0..238)
        .map(|k| {
            let th = std::f64::consts::PI * k as f64 / 237.0;
            [0.75e-3 + 0.35045e-3 * th.cos(), 0.35045e-3 * th.sin()]
        })
        .collect();
    let forces: Vec<[f64; 2]> = pts.iter().map(|p| [p[1] * 1e-3, -p[0] * 1e-3]).collect();
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let mut flow = ChannelFlow::new(&mesh, settings(pressure, Inertia::Unsteady)).unwrap();
        let a = &flow.assembler;
        let n = a.dofs.len();
        let mut signs = vec![1i8; n];
        for k in 0..a.dofs.pressure_dofs {
            signs[a.dofs.pressure_dof(k)] = -1;
        }
        let mass = 1000.0 * channel.hs * channel.hs / 1e-3 / 1e-3;
        let spec = OperatorSpec {
            mass,
            viscous: ViscousForm::Gradient,
            convection: Convection::None,
        };
        let pattern = a.pattern(&flow.constraints, false);
        let (t_asm, op) = median(|| a.assemble_operator(&spec, &flow.constraints, &pattern));
        println!("{}: {n} unknowns, assembly {:.3} s", pressure.name(), t_asm);
        println!(
            "  {:<34} {:>8} {:>9} {:>9} {:>11} {:>10} {:>10}",
            "LDLᵀ order", "L nnz", "symbolic", "numeric", "back-solve", "residual", "checked"
        );
        let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
        let mut x = Vec::new();
        for (label, slopes) in [
            ("pressures after all velocities", usize::MAX),
            ("P1disc slopes early (new default)", SLOPES_AFTER),
        ] {
            let (t_sym, sym) = median(|| {
                let order = saddle_point_order_with(a, &flow.constraints, slopes).unwrap();
                Symbolic::ldlt(&op.matrix, Some(&order)).unwrap()
            });
            let l_nnz = match &sym {
                Symbolic::Ldlt(s) => s.len_val(),
                Symbolic::Lu(_) => 0,
            };
            let (t_num, fact) =
                median(|| Factorised::new(op.matrix.clone(), &sym, &signs).unwrap());
            let (t_solve, (_, res1)) = median(|| fact.solve_unrefined(&b));
            let (t_chk, xs) = median(|| fact.solve(&b).unwrap());
            x = xs;
            println!(
                "  {:<34} {:>7.2}M {:>7.3} s {:>7.3} s {:>8.2} ms {:>10.2e} {:>7.2} ms",
                label,
                l_nnz as f64 / 1e6,
                t_sym,
                t_num,
                1e3 * t_solve,
                res1,
                1e3 * t_chk
            );
        }
        // The semi-implicit (Oseen) operator with w = the steady Stokes flow.
        let w = flow.solve_steady(&[], &[]).unwrap();
        let a = &flow.assembler;
        let c = 1000.0 * channel.hs / 1e-3;
        let oseen = OperatorSpec {
            mass,
            viscous: ViscousForm::Gradient,
            convection: Convection::Oseen {
                w: &w,
                coefficient: c,
            },
        };
        let op_pattern = a.pattern(&flow.constraints, oseen.couples_components());
        let op = a.assemble_operator(&oseen, &flow.constraints, &op_pattern);
        let (t_sym, sym) = median(|| Symbolic::lu(&op.matrix).unwrap());
        let (t_num, lu) = median(|| Factorised::new(op.matrix.clone(), &sym, &signs).unwrap());
        let (t_solve, (_, res1)) = median(|| lu.solve_unrefined(&b));
        println!(
            "  semi-implicit LU (COLAMD): symbolic {t_sym:.3} s, numeric {t_num:.3} s, \
             back-solve {:.2} ms, residual {res1:.2e}",
            1e3 * t_solve
        );
        let (t_pts, _) = median(|| {
            let set = PointSet::locate(&mesh, &a.dofs, &pts).unwrap();
            let mut rhs = vec![0.0; n];
            set.spread(&a.dofs, &forces, 1.0, &mut rhs);
            set.sample(&a.dofs, &x)
        });
        flow.set_initial_rest();
        flow.trial_step(1e-3, &pts, &forces).unwrap(); // factorises once
        let (t_step, _) = median(|| flow.trial_step(1e-3, &pts, &forces).unwrap());
        let mut full = ChannelFlow::new(&mesh, settings(pressure, Inertia::Full)).unwrap();
        full.set_initial_steady().unwrap();
        full.trial_step(1e-3, &pts, &forces).unwrap(); // symbolic LU
        full.commit().unwrap();
        let (t_first, _) = median(|| {
            full.commit().ok(); // every trial a new step (commit needs a trial: first is one)
            full.trial_step(1e-3, &pts, &forces).unwrap()
        });
        let (t_again, _) = median(|| full.trial_step(1e-3, &pts, &forces).unwrap());
        println!(
            "  238 points spread+sample {:.3} ms; trial step: unsteady {:.2} ms, full first \
             trial of a step {:.3} s, full further trials {:.2} ms",
            1e3 * t_pts,
            1e3 * t_step,
            t_first,
            1e3 * t_again
        );
    }
}
