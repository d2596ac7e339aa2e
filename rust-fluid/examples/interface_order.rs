//! Where the first order of the immersed boundary comes from: the order of the membrane
//! velocity under a **normal** and under a **tangential** load, separately
//! (docs/STUDIES.md §3, "Where the first order comes from").
//!
//! A fixed half circle (R = 0.2 mm, centre on the axis at x = 0.75 mm, in the seed channel)
//! carries a smooth line load, either normal, `f = A cos 2θ n`, or tangential,
//! `f = A sin 2θ τ` (A = 1e-3 N/m², both mirror-symmetric about the axis), as nodal forces
//! `F_k = f(θ_k) Δs_k` (Eq. 18's lumping). Steady Stokes; the velocity the load adds (a solve
//! with it minus one without) is sampled at the nodes, on meshes ny = 9, 18, 36, 72 with
//! nx = 9·ny (the paper's aspect) and 80·ny/9 segments, so every coarse node is a node of
//! every finer level. The printed differences between levels are at the coarse nodes, in the
//! max norm relative to the finest level's largest velocity, with the observed order from
//! each pair of differences. No reference solution is needed for an order.
//!
//! The theory (the jump conditions of a line force in Stokes flow): a normal load makes the
//! pressure jump and leaves the velocity C¹ across the membrane; a tangential load puts a kink
//! in the velocity, `μ[∂u/∂n] = −f_τ τ`. A regularised transfer smears the kink over the
//! transfer's width, an error of first order in h.
//!
//! `cargo run --release -p capsule-fluid --example interface_order` (about 2 minutes).

use capsule_case::case::{Inertia, MeshSpec, Sampling, Spreading, TimeScheme, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::points::PointSet;
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use std::f64::consts::PI;

const LEVELS: usize = 4;
const COARSE_SEGMENTS: usize = 80;

#[derive(Clone, Copy, PartialEq)]
enum Load {
    Normal,
    Tangential,
}

/// The velocity (m/s) the load adds at the nodes of level `level` (ny = 9·2^level).
fn load_velocity(
    sampling: Sampling,
    spreading: Spreading,
    load: Load,
    level: usize,
) -> Vec<[f64; 2]> {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let (x0, radius, amplitude) = (0.75e-3, 0.2e-3, 1e-3);
    let ny = 9usize << level;
    let segments = COARSE_SEGMENTS << level;
    let mesh = QuadMesh::channel(&channel, &MeshSpec { nx: 9 * ny, ny });
    let settings = FluidSettings {
        density: 1000.0,
        viscosity: 1e-3,
        pressure: PressureSpace::P1Disc,
        viscous_form: ViscousForm::Gradient,
        inertia: Inertia::None,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: 1e-3,
        newton: NewtonSettings::default(),
        sampling,
        spreading,
    };
    let mut flow = ChannelFlow::new(&mesh, settings).expect("the seed channel's fluid");
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let ds = PI * radius / segments as f64;
    let points: Vec<[f64; 2]> = (0..=segments)
        .map(|k| [x0 + radius * theta(k).cos(), radius * theta(k).sin()])
        .collect();
    let forces: Vec<[f64; 2]> = (0..=segments)
        .map(|k| {
            let th = theta(k);
            let weight = if k == 0 || k == segments {
                0.5 * ds
            } else {
                ds
            };
            let (direction, density) = match load {
                Load::Normal => ([th.cos(), th.sin()], (2.0 * th).cos()),
                Load::Tangential => ([-th.sin(), th.cos()], (2.0 * th).sin()),
            };
            direction.map(|c| weight * amplitude * density * c)
        })
        .collect();
    let loaded = flow.solve_steady(&points, &forces).expect("Stokes solve");
    let unloaded = flow
        .solve_steady(&points, &vec![[0.0; 2]; points.len()])
        .expect("Stokes solve");
    let set = PointSet::locate(&mesh, flow.dofs(), &points).expect("points inside");
    let with = flow.transfer.sample(flow.dofs(), &set, &points, &loaded);
    let without = flow.transfer.sample(flow.dofs(), &set, &points, &unloaded);
    let step = 1usize << level;
    (0..=COARSE_SEGMENTS)
        .map(|k| {
            [
                with[k * step][0] - without[k * step][0],
                with[k * step][1] - without[k * step][1],
            ]
        })
        .collect()
}

fn main() {
    println!("membrane velocity of a fixed half circle under a smooth load, steady Stokes,");
    println!("ny = 9, 18, 36, 72 with nx = 9·ny; max-norm differences between levels at the coarse nodes");
    for (sampling, spreading) in [
        (Sampling::StreamFunction, Spreading::Adjoint),
        (Sampling::Basis, Spreading::Basis),
    ] {
        for load in [Load::Normal, Load::Tangential] {
            let levels: Vec<Vec<[f64; 2]>> = (0..LEVELS)
                .map(|l| load_velocity(sampling, spreading, load, l))
                .collect();
            let scale = levels[LEVELS - 1]
                .iter()
                .map(|u| u[0].hypot(u[1]))
                .fold(0.0, f64::max);
            let differences: Vec<f64> = (1..LEVELS)
                .map(|l| {
                    levels[l]
                        .iter()
                        .zip(&levels[l - 1])
                        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
                        .fold(0.0, f64::max)
                        / scale
                })
                .collect();
            let name = match load {
                Load::Normal => "normal",
                Load::Tangential => "tangential",
            };
            print!("{sampling:?}/{spreading:?}, {name} load: |U|max {scale:.3e} m/s; differences");
            for (l, d) in differences.iter().enumerate() {
                match l {
                    0 => print!(" {d:.3e}"),
                    _ => print!(", {d:.3e} (order {:.2})", (differences[l - 1] / d).log2()),
                }
            }
            println!();
        }
    }
}
