//! Benchmark of the coupling transport (docs/BENCHMARKS.md, "Coupling"): what a `solve_step`
//! exchange with the FEniCSx server costs beyond the solve itself.
//!
//! ```text
//! cargo run --release -p capsule-fenicsx --example coupling_overhead -- [CASE] [--repeats N]
//! ```
//!
//! On the case's mesh and membrane (default `cases/paper/fig3.toml`: 27×243, 238 points):
//!
//! 1. **codec**: in-process `encode` + `decode` of a `solve_step` request and of its
//!    `step_result` reply (the Rust side's encoding work per exchange);
//! 2. **round trip**: `solve_step` + `rewind` against the server with `--fluid
//!    analytic-stand-in` (closed-form answer, no FEM): ZeroMQ both ways, the encoding and
//!    decoding on both sides, the server's dispatch — everything but the solve, an upper bound
//!    of the transport per exchange since the stand-in's own work is included;
//! 3. **solve**: `solve_step` + `rewind` against the real FEniCSx server, as the run sees it.
//!
//! The transport share of a coupled step is (2)/(3), each coupling iteration being one
//! exchange. Medians over `--repeats` exchanges (default 20 for the solve, 10× that for the
//! others), after one warm-up.

use capsule_case::case::Case;
use capsule_coupling::fluid::FluidSolver;
use capsule_fenicsx::server_process::{FenicsxServer, ServerOptions};
use capsule_fenicsx::{ClientOptions, ZmqFluid};
use capsule_membrane::Membrane;
use capsule_protocol::{decode, encode, Message};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_exchanges(fluid: &mut ZmqFluid, case: &Case, n: usize) -> Vec<f64> {
    let (membrane, x) = Membrane::from_capsule(case.capsules.first().expect("a capsule case"));
    let f = membrane.nodal_forces(&x);
    fluid.solve_step(case.time.dt, &x, &f).unwrap(); // warm-up
    fluid.rewind().unwrap();
    (0..n)
        .map(|_| {
            let t = Instant::now();
            fluid.solve_step(case.time.dt, &x, &f).unwrap();
            let s = t.elapsed().as_secs_f64();
            fluid.rewind().unwrap();
            s
        })
        .collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut case_path = PathBuf::from("cases/paper/fig3.toml");
    let mut repeats = 20usize;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeats" => repeats = args.next().and_then(|v| v.parse().ok()).expect("N"),
            other => case_path = PathBuf::from(other),
        }
    }
    let case = Case::from_file(&case_path).unwrap_or_else(|e| panic!("{e}"));
    let (membrane, x) = Membrane::from_capsule(case.capsules.first().expect("a capsule case"));
    let f = membrane.nodal_forces(&x);
    let n = x.len();

    // 1. codec
    let to = |v: &[nalgebra::Vector2<f64>]| v.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
    let request = Message::SolveStep {
        dt: case.time.dt,
        positions: to(&x),
        forces: to(&f),
    };
    let reply = Message::StepResult {
        inlet_pressure: 0.25,
        velocities: to(&f),
    };
    let codec: Vec<f64> = (0..10 * repeats)
        .map(|_| {
            let t = Instant::now();
            let a = decode(&encode(&request).unwrap()).unwrap();
            let b = decode(&encode(&reply).unwrap()).unwrap();
            std::hint::black_box((a, b));
            t.elapsed().as_secs_f64()
        })
        .collect();

    let dir = std::env::temp_dir().join(format!("capsule-bench-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("mesh")).unwrap();
    case.quad_mesh()
        .write_msh(dir.join("mesh/mesh.msh"))
        .unwrap();
    let run = |solver: &str, count: usize| {
        let options = ServerOptions {
            solver: solver.into(),
            ..ServerOptions::new(1)
        };
        let log = dir.join(format!("{solver}.log"));
        let server = FenicsxServer::spawn_with(&log, &options).unwrap_or_else(|e| panic!("{e}"));
        let client = ClientOptions {
            timeout: Duration::from_secs(600),
            liveness: Some(Box::new(server.liveness())),
            ..ClientOptions::default()
        };
        let setup = Instant::now();
        let mut fluid = ZmqFluid::connect_with(server.endpoint(), &case, &dir.join("mesh"), client)
            .unwrap_or_else(|e| panic!("{e}; log {}", log.display()));
        fluid.initialise().unwrap();
        let setup = setup.elapsed().as_secs_f64();
        let times = time_exchanges(&mut fluid, &case, count);
        fluid.shutdown().unwrap();
        (setup, times)
    };
    let (_, trip) = run("analytic-stand-in", 10 * repeats);
    let (setup, solve) = run("fenicsx", repeats);
    let _ = std::fs::remove_dir_all(&dir);

    let (c, r, s) = (median(codec), median(trip), median(solve));
    println!(
        "case {} ({}×{} cells, {n} membrane points)",
        case.name, case.mesh.nx, case.mesh.ny
    );
    println!(
        "codec (Rust encode+decode, request+reply)  {:9.3} ms",
        1e3 * c
    );
    println!(
        "round trip with the stand-in (no FEM)      {:9.3} ms",
        1e3 * r
    );
    println!(
        "solve_step with FEniCSx (as the run sees)  {:9.3} ms",
        1e3 * s
    );
    println!("FEniCSx configure + initialise             {:9.3} s", setup);
    println!(
        "transport share of an exchange             {:9.3} %",
        100.0 * r / s
    );
}
