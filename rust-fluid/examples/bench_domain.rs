//! What the half channel saves (`channel.domain = "auto"` picks it for a symmetric scene): the
//! Rust fluid on the paper's seed channel, `nx × ny` = 243 × 27 cells between the axis and the
//! wall, in the half channel (27 rows) and the full one (54 rows), Q2–P1disc, gradient form,
//! medians of 5 on one core of
//! - the set-up `ChannelFlow::new` (DOF map, constraints, sparsity, symbolic analysis),
//! - the steady single-phase solve (Stokes: assembly, factorisation, solve; and Newton for
//!   full Navier–Stokes at Re = 1), the whole cost of a single-phase run,
//! - one unsteady trial step (dt = 1e-3, factor cached, no points) — the per-step cost of a
//!   run with a capsule, which a full-channel membrane would pay.
//!
//! The steady inlet pressures of both domains are printed with their relative difference.
//!
//! `cargo run --release -p capsule-fluid --example bench_domain`

use capsule_case::case::{Inertia, MeshSpec, Sampling, Spreading, TimeScheme, ViscousForm};
use capsule_case::channel::Domain;
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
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

fn settings(inertia: Inertia) -> FluidSettings {
    FluidSettings {
        density: 1000.0,
        viscosity: 1e-3,
        pressure: PressureSpace::P1Disc,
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
    println!("seed channel, 243 × 27 cells between the axis and the wall, Q2–P1disc, medians of 5");
    println!("| domain | unknowns | set-up | steady Stokes | steady Navier–Stokes | unsteady step | ΔP Stokes (Pa) |");
    println!("|---|---|---|---|---|---|---|");
    let mut pressures = Vec::new();
    for domain in [Domain::Half, Domain::Full] {
        let mesh = QuadMesh::channel(
            &channel.clone().with_domain(domain),
            &MeshSpec { nx: 243, ny: 27 },
        );
        let (t_new, flow) = median(|| ChannelFlow::new(&mesh, settings(Inertia::None)).unwrap());
        let unknowns = flow.dofs().len();
        let (t_stokes, p) = median(|| {
            let mut f = ChannelFlow::new(&mesh, settings(Inertia::None)).unwrap();
            f.steady_single_phase().unwrap()
        });
        let (t_ns, _) = median(|| {
            let mut f = ChannelFlow::new(&mesh, settings(Inertia::Full)).unwrap();
            f.steady_single_phase().unwrap()
        });
        let mut f = ChannelFlow::new(&mesh, settings(Inertia::Unsteady)).unwrap();
        f.set_initial_rest();
        f.trial_step(1e-3, &[], &[]).unwrap(); // factorises once
        let (t_step, _) = median(|| f.trial_step(1e-3, &[], &[]).unwrap());
        println!(
            "| {} | {unknowns} | {:.3} s | {:.3} s | {:.3} s | {:.1} ms | {p:.12e} |",
            domain.name(),
            t_new,
            t_stokes,
            t_ns,
            1e3 * t_step
        );
        pressures.push(p);
    }
    println!(
        "ΔP full/half − 1 = {:.1e}",
        pressures[1] / pressures[0] - 1.0
    );
}
