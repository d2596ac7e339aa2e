//! The tangential mobility and the inlet pressure of a fixed circle's tangential load, mode by
//! mode, through the point forces (the immersed boundary) and through the kink field built
//! from the nodes (`transfer::kink_field`; docs/STUDIES.md §3, "The kink in the transfer: a
//! first prototype").
//!
//! A fixed half circle (R = 0.3185 mm, the study capsule's rest radius, centre on the axis at
//! x = 0.75 mm) on `9·ny × ny` cells with `segments` segments carries the nodal tangential
//! forces `g_k = 1e-6 sin(mθ_k)` N/m, steady Stokes. Printed per transfer: the mobility
//! `⟨U·τ, g⟩/⟨g, g⟩` for m = 1, 2, 4, 8, 16, 32 and the least over every m < segments (a
//! negative one makes the coupled problem unstable), and the load's inlet pressure for
//! m = 1, 2, 4, 8 beside the reciprocal theorem's `−Σ F·u₀(X)/Q` (u₀ the unloaded flow sampled
//! at the nodes; an estimate, not a reference).
//!
//! `cargo run --release -p capsule-fluid --example kink_mobility -- [ny] [segments]
//! [smoothing] [inner] [width] [levels] [depth]` (defaults 9, 80, 0, 0.25, 0.5, 1, 3:
//! `KinkSettings`), or `-- ny segments normal:SMOOTHING,BAND[,DECAY]` for the kink field in
//! the membrane's frame (`KinkFrame::Normal`).

use capsule_case::case::{
    Inertia, MeshSpec, Sampling, Spreading, StreamSpline, TimeScheme, ViscousForm,
};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::points::PointSet;
use capsule_fluid::transfer::kink_field::{KinkFrame, KinkSettings};
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use std::f64::consts::PI;

fn arg<T: std::str::FromStr>(k: usize, default: T) -> T {
    std::env::args()
        .nth(k)
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("argument {k}: {v:?} is not a number"))
        })
        .unwrap_or(default)
}

fn main() {
    let (ny, segs): (usize, usize) = (arg(1, 9), arg(2, 80));
    let normal = std::env::args().nth(3).and_then(|a| {
        let v: Vec<f64> = a
            .strip_prefix("normal:")?
            .split(',')
            .map(|x| x.parse().expect("normal:SMOOTHING,BAND[,DECAY]"))
            .collect();
        Some(KinkSettings {
            smoothing: v[0],
            frame: KinkFrame::Normal {
                band: v[1],
                decay: v.get(2).is_none_or(|&d| d != 0.0),
            },
            ..KinkSettings::default()
        })
    });
    let kink = normal.unwrap_or_else(|| KinkSettings {
        smoothing: arg(3, 0.0),
        inner: arg(4, 0.25),
        width: arg(5, 0.5),
        levels: arg(6, 1),
        depth: arg(7, 3.0),
        ..KinkSettings::default()
    });
    let (radius, x0, mu, mean) = (0.3185e-3, 0.75e-3, 1e-3, 1e-3);
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let mesh = QuadMesh::channel(&channel, &MeshSpec { nx: 9 * ny, ny });
    let settings = FluidSettings {
        density: 1000.0,
        viscosity: mu,
        pressure: PressureSpace::P1Disc,
        viscous_form: ViscousForm::Gradient,
        inertia: Inertia::None,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: mean,
        newton: NewtonSettings::default(),
        sampling: Sampling::StreamFunction,
        stream_spline: StreamSpline::QuasiInterpolating,
        spreading: Spreading::Adjoint,
    };
    let theta = |k: usize| PI * k as f64 / segs as f64;
    let points: Vec<[f64; 2]> = (0..=segs)
        .map(|k| [x0 + radius * theta(k).cos(), radius * theta(k).sin()])
        .collect();
    println!("{}×{ny} cells, {segs} segments, {kink:?}", 9 * ny);
    for (name, transfer) in [("point forces", None), ("kink field", Some(kink))] {
        let mut flow = ChannelFlow::new(&mesh, settings).expect("the seed channel");
        flow.kink_transfer = transfer;
        let zero = flow
            .solve_steady(&points, &vec![[0.0; 2]; points.len()])
            .expect("Stokes solve");
        let set = PointSet::locate(&mesh, flow.dofs(), &points).expect("points inside");
        let u0 = flow.transfer.sample(flow.dofs(), &set, &points, &zero);
        let (mut line, mut least) = (String::new(), (f64::MAX, 0));
        for m in 1..segs {
            let g = |k: usize| {
                if k == 0 || k == segs {
                    0.0
                } else {
                    1e-6 * (m as f64 * theta(k)).sin()
                }
            };
            let forces: Vec<[f64; 2]> = (0..=segs)
                .map(|k| [-g(k) * theta(k).sin(), g(k) * theta(k).cos()])
                .collect();
            let u = flow.solve_steady(&points, &forces).expect("Stokes solve");
            let us = flow.transfer.sample(flow.dofs(), &set, &points, &u);
            let (num, den) = (1..segs).fold((0.0, 0.0), |(n, d), k| {
                let tau = [-theta(k).sin(), theta(k).cos()];
                let du = [us[k][0] - u0[k][0], us[k][1] - u0[k][1]];
                (
                    n + g(k) * (du[0] * tau[0] + du[1] * tau[1]),
                    d + g(k) * g(k),
                )
            });
            let mobility = num / den;
            if mobility < least.0 {
                least = (mobility, m);
            }
            if [1, 2, 4, 8].contains(&m) {
                let dp = flow.inlet_pressure_of(&u) - flow.inlet_pressure_of(&zero);
                let q = mean * channel.hs;
                let recip: f64 = -(0..=segs)
                    .map(|k| forces[k][0] * u0[k][0] + forces[k][1] * u0[k][1])
                    .sum::<f64>()
                    / q;
                line += &format!(" m{m}: ΔP {dp:.4e} Pa (reciprocal {recip:.4e});");
            }
            if [1, 2, 4, 8, 16, 32].contains(&m) {
                line += &format!(" m{m}: mobility {mobility:.4e};");
            }
        }
        println!(
            "{name}:{line} least mobility {:.3e} (m = {})",
            least.0, least.1
        );
    }
}
