//! Does the immersed boundary's first-order tangential error change near the wall? The
//! calibration of the kink correction (`tangential_mobility.rs`) puts a fixed half circle of
//! R = 0.2 mm in the open part of the seed channel; the capsule's peak ΔP happens in the
//! throat, with the membrane a few cells from the wall (docs/STUDIES.md §3, "A sharp
//! reference", "Where the residual builds up").
//!
//! Here a fixed half circle at x₀ = 0.75 mm (H = 0.4288 mm there) of radius R carries the
//! smooth tangential load `f_τ = A sin 2θ` (Eq. 18's lumping, `F_k = f(θ_k)Δs_k`), steady
//! Stokes, and the velocity it adds at the nodes is computed twice on the same mesh and nodes:
//! - by the immersed boundary (the stream-function sampling with adjoint spreading);
//! - by the sharp solver (`ChannelFlow::solve_sharp`: the load held exactly, no transfer).
//!
//! Their tangential difference `e` against `q = h_n f_τ/μ` gives the transfer's coefficient
//! `c = −Σ e q / Σ q²` (nodes with |sin 2θ| ≥ 0.2), as `tangential_mobility` measures it
//! against its kink-free reference. Printed per R and ny = 9, 18, 36 (nx = 9·ny, 80·ny/9
//! segments): `c`, and `c` over the nodes nearer to the wall than two cells and over the
//! others. A `c` that rises near the wall is a near-wall term the open-channel calibration
//! cannot see. Beside it, the same comparison under the normal load `A cos 2θ n`: the relative
//! error of its mode, `⟨(U − U_sharp)·n, cos 2θ⟩ / ⟨U_sharp·n, cos 2θ⟩`.
//!
//! `cargo run --release -p capsule-fluid --example near_wall_mobility` (about 30 s).
//! `rust-app/tests/kink_correction.rs` checks the two coarser levels against the code's `c`.

use capsule_case::case::{
    Inertia, MeshSpec, Sampling, Spreading, StreamSpline, TimeScheme, ViscousForm,
};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::points::PointSet;
use capsule_fluid::single_layer::{LoadedPolygon, SingleLayer};
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use std::f64::consts::PI;

const X0: f64 = 0.75e-3;
const AMPLITUDE: f64 = 1e-3;
const VISCOSITY: f64 = 1e-3;

pub struct Fit {
    /// `c` over all the nodes (|sin 2θ| ≥ 0.2), over those within two cells of the wall, and
    /// over the others.
    pub all: f64,
    pub near: f64,
    pub far: f64,
    pub nodes_near: usize,
    /// Under the normal load `A cos 2θ n`: `⟨(U − U_sharp)·n, cos 2θ⟩ / ⟨U_sharp·n, cos 2θ⟩`.
    pub normal: f64,
}

/// The velocity the nodal `forces` add at the nodes through the immersed boundary, and the
/// sharp solver's for the same line load `density` on the mirrored polygon `ring`.
pub fn both(
    flow: &mut ChannelFlow,
    points: &[[f64; 2]],
    forces: &[[f64; 2]],
    ring: &[[f64; 2]],
    density: Vec<[f64; 2]>,
) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let zero = vec![[0.0; 2]; points.len()];
    let loaded = flow.solve_steady(points, forces).expect("Stokes solve");
    let unloaded = flow.solve_steady(points, &zero).expect("Stokes solve");
    let set = PointSet::locate(&flow.mesh, flow.dofs(), points).expect("points inside");
    let with = flow.transfer.sample(flow.dofs(), &set, points, &loaded);
    let without = flow.transfer.sample(flow.dofs(), &set, points, &unloaded);
    let layer = |d: Vec<[f64; 2]>| {
        SingleLayer::new(
            vec![LoadedPolygon {
                points: ring.to_vec(),
                density: d,
            }],
            VISCOSITY,
        )
    };
    let nodes: Vec<(usize, usize)> = (0..points.len()).map(|k| (0, k)).collect();
    let n = density.len();
    let sharp_with = flow
        .solve_sharp(&layer(density), &nodes)
        .expect("sharp solve");
    let sharp_without = flow
        .solve_sharp(&layer(vec![[0.0; 2]; n]), &nodes)
        .expect("sharp solve");
    let diff = |a: &[[f64; 2]], b: &[[f64; 2]]| -> Vec<[f64; 2]> {
        a.iter()
            .zip(b)
            .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
            .collect()
    };
    (
        diff(&with, &without),
        diff(&sharp_with.velocities, &sharp_without.velocities),
    )
}

/// Steady Stokes (μ = 1e-3 Pa·s) on `nx × ny` cells of `channel`, with the stream-function
/// transfer (the interpolating spline) and its adjoint spreading.
pub fn steady_flow(channel: &Channel, nx: usize, ny: usize) -> ChannelFlow {
    steady_flow_with(channel, nx, ny, StreamSpline::Interpolating)
}

/// [`steady_flow`] through the stream function's spline `spline`.
pub fn steady_flow_with(
    channel: &Channel,
    nx: usize,
    ny: usize,
    spline: StreamSpline,
) -> ChannelFlow {
    let mesh = QuadMesh::channel(channel, &MeshSpec { nx, ny });
    let settings = FluidSettings {
        density: 1000.0,
        viscosity: VISCOSITY,
        pressure: PressureSpace::P1Disc,
        viscous_form: ViscousForm::Gradient,
        inertia: Inertia::None,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: 1e-3,
        newton: NewtonSettings::default(),
        sampling: Sampling::StreamFunction,
        stream_spline: spline,
        spreading: Spreading::Adjoint,
    };
    ChannelFlow::new(&mesh, settings).expect("the seed channel's fluid")
}

/// A fixed half circle of `segments` segments centred on the axis at `x0` carrying the line
/// load `density(θ)·direction(θ)`: its nodes `(θ_k = πk/segments)`, their Eq. 18 nodal forces
/// (`F_k = f(θ_k) Δs_k`, half a segment at the axis nodes), and the mirrored closed polygon
/// with the load at its vertices (the sharp solver's input).
pub struct LoadedHalfCircle {
    pub points: Vec<[f64; 2]>,
    pub forces: Vec<[f64; 2]>,
    pub ring: Vec<[f64; 2]>,
    pub line_load: Vec<[f64; 2]>,
}

pub fn loaded_half_circle(
    x0: f64,
    radius: f64,
    segments: usize,
    direction: impl Fn(f64) -> [f64; 2],
    density: impl Fn(f64) -> f64,
) -> LoadedHalfCircle {
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let ds = PI * radius / segments as f64;
    let node = |k: usize| [x0 + radius * theta(k).cos(), radius * theta(k).sin()];
    let load = |k: usize| direction(theta(k)).map(|c| density(theta(k)) * c);
    LoadedHalfCircle {
        points: (0..=segments).map(node).collect(),
        forces: (0..=segments)
            .map(|k| {
                let w = if k == 0 || k == segments { 0.5 } else { 1.0 } * ds;
                direction(theta(k)).map(|c| w * density(theta(k)) * c)
            })
            .collect(),
        ring: (0..2 * segments).map(node).collect(),
        line_load: (0..2 * segments).map(load).collect(),
    }
}

/// The fit for the circle of radius `radius` (m) on the mesh `9·ny × ny`.
pub fn fit(radius: f64, ny: usize) -> Fit {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let nx = 9 * ny;
    let mut flow = steady_flow(&channel, nx, ny);
    let segments = 80 * ny / 9;
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let tau = |k: usize| [-theta(k).sin(), theta(k).cos()];
    let normal = |k: usize| [theta(k).cos(), theta(k).sin()];
    let tangential = loaded_half_circle(
        X0,
        radius,
        segments,
        |t| [-t.sin(), t.cos()],
        |t| AMPLITUDE * (2.0 * t).sin(),
    );
    let points = tangential.points.clone();
    let (ib, sharp) = both(
        &mut flow,
        &points,
        &tangential.forces,
        &tangential.ring,
        tangential.line_load,
    );
    // The normal load A cos 2θ n.
    let loaded = loaded_half_circle(
        X0,
        radius,
        segments,
        |t| [t.cos(), t.sin()],
        |t| AMPLITUDE * (2.0 * t).cos(),
    );
    let (ib_n, sharp_n) = both(
        &mut flow,
        &points,
        &loaded.forces,
        &loaded.ring,
        loaded.line_load,
    );
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..=segments {
        let w = if k == 0 || k == segments { 0.5 } else { 1.0 };
        let nk = normal(k);
        let along = |u: [f64; 2]| nk[0] * u[0] + nk[1] * u[1];
        let m = w * (2.0 * theta(k)).cos();
        num += m * (along(ib_n[k]) - along(sharp_n[k]));
        den += m * along(sharp_n[k]);
    }

    let dx = channel.length / nx as f64;
    let (mut sums, mut near) = ([[0.0; 2]; 3], 0);
    for k in 1..segments {
        let s = (2.0 * theta(k)).sin();
        if s.abs() < 0.2 {
            continue;
        }
        let t = tau(k);
        let along = |u: [f64; 2]| t[0] * u[0] + t[1] * u[1];
        let (ib, sharp) = (along(ib[k]), along(sharp[k]));
        let (x, y) = (points[k][0], points[k][1]);
        let dy = channel.height(x) / ny as f64;
        let (c, sn) = (theta(k).cos(), theta(k).sin());
        let q = (c * dx).hypot(sn * dy) * AMPLITUDE * s / VISCOSITY;
        let e = ib - sharp;
        let is_near = channel.height(x) - y < 2.0 * dy;
        near += is_near as usize;
        for (i, on) in [true, is_near, !is_near].into_iter().enumerate() {
            if on {
                sums[i][0] += e * q;
                sums[i][1] += q * q;
            }
        }
    }
    let c = |s: [f64; 2]| if s[1] > 0.0 { -s[0] / s[1] } else { f64::NAN };
    Fit {
        all: c(sums[0]),
        near: c(sums[1]),
        far: c(sums[2]),
        nodes_near: near,
        normal: num / den,
    }
}

fn main() {
    println!("fixed half circle at x0 = 0.75 mm (H = 0.4288 mm), tangential load A sin 2θ,");
    println!("immersed boundary against the sharp solver on the same mesh and nodes");
    println!("R (mm), gap to the wall (mm), ny: c all nodes; c within two cells of the wall (nodes); c elsewhere");
    for radius in [0.2e-3, 0.3e-3, 0.36e-3, 0.39e-3] {
        for ny in [9, 18, 36] {
            let f = fit(radius, ny);
            println!(
                "{:.2} {:.3} {ny}: c = {:.4}; near {:.4} ({}); far {:.4}; normal load's modal error {:+.3e}",
                radius * 1e3,
                (0.4288e-3 - radius) * 1e3,
                f.all,
                f.near,
                f.nodes_near,
                f.far,
                f.normal
            );
        }
    }
}
