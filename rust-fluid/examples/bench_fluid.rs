//! Benchmark of the Rust fluid on the paper's 27×243 seed mesh (both discretisations):
//! assembly of the unsteady Stokes operator (dt = 1e-3), symbolic and numeric `LDLᵀ`, one
//! back-solve (with the residual check the solver always does, and without), point
//! spreading + sampling of 238 points, and a full trial step. Medians of 5.
//!
//! `cargo run --release -p capsule-fluid --example bench_fluid`

use capsule_case::case::{Inertia, MeshSpec, TimeScheme, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::assembly::{Convection, OperatorSpec};
use capsule_fluid::linear::{Factorised, Symbolic};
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

fn main() {
    let channel = Channel {
        hs: 0.5e-3,
        h0: 0.215e-3,
        length: 4.5e-3,
    };
    let mesh = QuadMesh::channel(&channel, &MeshSpec { nx: 243, ny: 27 });
    println!("27×243 seed mesh, unsteady Stokes operator at dt = 1e-3, medians of 5 (one core)");
    println!(
        "{:<10} {:>8} {:>10} {:>10} {:>10} {:>10} {:>11} {:>11} {:>12} {:>11}",
        "space",
        "unknowns",
        "L nnz",
        "assemble",
        "symbolic",
        "numeric",
        "back-solve",
        "checked",
        "238 pts",
        "trial step"
    );
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let settings = FluidSettings {
            density: 1000.0,
            viscosity: 1e-3,
            pressure,
            viscous_form: ViscousForm::Gradient,
            inertia: Inertia::Unsteady,
            time_scheme: TimeScheme::Bdf1,
            mean_velocity: 1e-3,
            newton: NewtonSettings::default(),
        };
        let mut flow = ChannelFlow::new(&mesh, settings).unwrap();
        let a = &flow.assembler;
        let n = a.dofs.len();
        let mut signs = vec![1i8; n];
        for k in 0..a.dofs.pressure_dofs {
            signs[a.dofs.pressure_dof(k)] = -1;
        }
        let spec = OperatorSpec {
            mass: 1000.0 * channel.hs * channel.hs / 1e-3 / 1e-3,
            viscous: ViscousForm::Gradient,
            convection: Convection::None,
        };
        let pattern = a.pattern(&flow.constraints, false);
        let (t_asm, op) = median(|| a.assemble_operator(&spec, &flow.constraints, &pattern));
        let (t_sym, sym) = median(|| {
            let order = capsule_fluid::ordering::saddle_point_order(a, &flow.constraints).unwrap();
            Symbolic::ldlt(&op.matrix, Some(&order)).unwrap()
        });
        let plain = Symbolic::ldlt(&op.matrix, None).unwrap();
        let plain_res = Factorised::new(op.matrix.clone(), &plain, &signs).map(|f| {
            let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
            (
                f.solve_unrefined(&b).1,
                f.solve(&b).map(|x| f.relative_residual(&x, &b)),
            )
        });
        let (t_num, fact) = median(|| Factorised::new(op.matrix.clone(), &sym, &signs).unwrap());
        let l_nnz = match &sym {
            Symbolic::Ldlt(s) => s.len_val(),
            Symbolic::Lu(_) => 0,
        };
        let b: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1000) as f64 * 1e-3).collect();
        let (t_solve_chk, x) = median(|| fact.solve(&b).unwrap());
        let res = fact.relative_residual(&x, &b);
        let (t_solve, (_, res1)) = median(|| fact.solve_unrefined(&b));
        // 238 points on a half circle (radius 0.35045 mm at x = 0.75 mm).
        let pts: Vec<[f64; 2]> = (0..238)
            .map(|k| {
                let th = std::f64::consts::PI * k as f64 / 237.0;
                [0.75e-3 + 0.35045e-3 * th.cos(), 0.35045e-3 * th.sin()]
            })
            .collect();
        let forces: Vec<[f64; 2]> = pts.iter().map(|p| [p[1] * 1e-3, -p[0] * 1e-3]).collect();
        let (t_pts, _) = median(|| {
            let set = PointSet::locate(&mesh, &a.dofs, &pts).unwrap();
            let mut rhs = vec![0.0; n];
            set.spread(&a.dofs, &forces, 1.0, &mut rhs);
            set.sample(&a.dofs, &x)
        });
        flow.set_initial_rest();
        flow.trial_step(1e-3, &pts, &forces).unwrap(); // factorises once
        let (t_step, _) = median(|| flow.trial_step(1e-3, &pts, &forces).unwrap());
        println!(
            "{:<10} {:>8} {:>9.2}M {:>9.3}s {:>9.3}s {:>9.3}s {:>9.2}ms {:>9.2}ms {:>10.3}ms {:>9.2}ms",
            pressure.name(),
            n,
            l_nnz as f64 / 1e6,
            t_asm,
            t_sym,
            t_num,
            1e3 * t_solve,
            1e3 * t_solve_chk,
            1e3 * t_pts,
            1e3 * t_step
        );
        println!(
            "           relative residual: one back-solve {res1:.2e}, checked solve {res:.2e}; \
             plain AMD instead: {}",
            match plain_res {
                Ok((r1, Ok(r))) => format!("one back-solve {r1:.2e}, after refinement {r:.2e}"),
                Ok((r1, Err(e))) => format!("one back-solve {r1:.2e}, {e}"),
                Err(e) => e.to_string(),
            }
        );
    }
}
