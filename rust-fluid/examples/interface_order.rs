//! Where the first order of the immersed boundary comes from: the order of the membrane
//! velocity under a **normal** and under a **tangential** load, separately, and a prototype
//! of the correction that removes the tangential load's first order (docs/STUDIES.md §3,
//! "Where the first order comes from").
//!
//! A fixed half circle (R = 0.2 mm, centre on the axis at x = 0.75 mm, in the seed channel)
//! carries a smooth line load, either normal, `f = A cos 2θ n`, or tangential,
//! `f = A sin 2θ τ` (A = 1e-3 N/m², both mirror-symmetric about the axis), as nodal forces
//! `F_k = f(θ_k) Δs_k` (Eq. 18's lumping). Steady Stokes; the velocity the load adds (a solve
//! with it minus one without) is sampled at the nodes, on meshes ny = 9, 18, 36, 72 with
//! nx = 9·ny (the paper's aspect) and 80·ny/9 segments, so every coarse node is a node of
//! every finer level. Printed: the max-norm differences between levels at the coarse nodes
//! (relative to the finest level's largest velocity) with the observed order of each pair,
//! and the load's modal projection `P = ⟨U·τ, sin 2θ⟩` per level. No reference solution is
//! needed for an order.
//!
//! The theory (the jump conditions of a line force in Stokes flow, outside minus inside, n
//! the outer normal): a normal load makes the pressure jump, `[p] = f_n`, and leaves the
//! velocity C¹ across the membrane; a tangential load puts a kink in it, `μ[∂u/∂n] = −f_τ τ`.
//! A regularised transfer smears the kink over its width: an error of first order in h.
//!
//! **The kink correction** (tangential load only) takes the kink out of the unknown:
//! `u = u_s + u_J` with `u_J = curl ψ_J`, `ψ_J = ½ J(θ) (r − R)² χ(r)` inside the circle and 0
//! outside, `J = −f_τ/μ`, `χ` a C³ step from 0 at r = R/4 to 1 at 3R/4. `u_J` is
//! divergence-free, vanishes on the membrane with `∇ψ_J`, and has exactly the kink of the
//! jump condition. Since `a(u_J, v) = −∫_in μΔu_J·v + ∫_Γ μ(∂u_J/∂n)_in·v = −∫_in μΔu_J·v −
//! ∫_Γ f_τ τ·v`, the smooth part solves Stokes with the bulk load `μΔu_J` inside the circle
//! and **no** line load; it is integrated with the composite rule
//! (`ChannelFlow::add_body_force_composite`, 16×16 sub-cells where the circle cuts a cell),
//! and the membrane velocity is the stream-function sample of `u_s` (`u_J = 0` there).
//!
//! **The kink field from the nodes** (`transfer::kink_field`, the general construction a
//! capsule needs): the same decomposition built by the fluid from the nodal forces alone, with
//! splines in θ about the ring's centroid for `R(θ)` and `J(θ)`, the nodal forces' tangential
//! parts taken off the point forces, and the bulk load integrated by clipping sub-cell
//! triangles at the membrane. It must reproduce the correction's order and limit.
//!
//! `cargo run --release -p capsule-fluid --example interface_order` (about 1 minute).
//! `tests/interface_order.rs` checks the first two rows' orders on the three coarser levels.

use capsule_case::case::{
    Inertia, MeshSpec, Sampling, Spreading, StreamSpline, TimeScheme, ViscousForm,
};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::points::PointSet;
use capsule_fluid::transfer::kink_field::{step, KinkFrame, KinkSettings};
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use std::f64::consts::PI;

const LEVELS: usize = 4;
pub const COARSE_SEGMENTS: usize = 80;
const X0: f64 = 0.75e-3;
const RADIUS: f64 = 0.2e-3;
const AMPLITUDE: f64 = 1e-3;
const VISCOSITY: f64 = 1e-3;

#[derive(Clone, Copy, PartialEq)]
pub enum Load {
    Normal,
    Tangential,
    /// The tangential load through the kink correction.
    TangentialCorrected,
    /// The tangential nodal forces through the kink field the fluid builds from the nodes
    /// (`transfer::kink_field`, `KinkSettings::default()`: the same band as the correction's).
    TangentialKinkField,
    /// The same through the kink field in the membrane's own frame (`KinkFrame::Normal`,
    /// band half the radius, the modes decaying by the heat kernel, no smoothing).
    TangentialKinkNormal,
}

/// The bulk load `μΔu_J = μ curl(Δψ_J)` (N/m³) of the kink correction at `(x, y)` (m).
/// With `ψ_J = J(θ) g(r)`, `g = ½(r − R)²χ` and `J'' = −4J`: `Δψ_J = J G(r)`,
/// `G = g'' + g'/r − 4g/r²`, and `curl Φ = (∂_yΦ, −∂_xΦ)` from `Φ_r = J G'`, `Φ_θ = J' G`.
fn kink_bulk_load(x: f64, y: f64) -> [f64; 2] {
    let (dx, dy) = (x - X0, y);
    let r = dx.hypot(dy);
    let (r0, r1) = (0.25 * RADIUS, 0.75 * RADIUS);
    if r >= RADIUS || r <= r0 {
        return [0.0; 2];
    }
    let w = r1 - r0;
    let s = step((r - r0) / w);
    let chi = [s[0], s[1] / w, s[2] / (w * w), s[3] / (w * w * w)];
    let e = r - RADIUS;
    let g = 0.5 * e * e * chi[0];
    let g1 = e * chi[0] + 0.5 * e * e * chi[1];
    let g2 = chi[0] + 2.0 * e * chi[1] + 0.5 * e * e * chi[2];
    let g3 = 3.0 * chi[1] + 3.0 * e * chi[2] + 0.5 * e * e * chi[3];
    let big_g = g2 + g1 / r - 4.0 * g / (r * r);
    let big_g1 = g3 + g2 / r - 5.0 * g1 / (r * r) + 8.0 * g / (r * r * r);
    let th = dy.atan2(dx);
    let j = -(AMPLITUDE / VISCOSITY) * (2.0 * th).sin();
    let j1 = -(AMPLITUDE / VISCOSITY) * 2.0 * (2.0 * th).cos();
    let (phi_r, phi_t) = (j * big_g1, j1 * big_g);
    let phi_x = th.cos() * phi_r - th.sin() * phi_t / r;
    let phi_y = th.sin() * phi_r + th.cos() * phi_t / r;
    [VISCOSITY * phi_y, -VISCOSITY * phi_x]
}

/// Sub-cells a side for the composite rule in cell `c`: 16 where the circle cuts it, 4 in
/// the rest of the load's annulus, 0 (skip) elsewhere.
fn subdivisions(flow: &ChannelFlow, c: usize) -> usize {
    let (geometry, ell) = (&flow.assembler.geometry, flow.scale);
    let radii: Vec<f64> = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .iter()
        .map(|&(xi, eta)| {
            let p = geometry.map(c, xi, eta);
            (p[0] * ell - X0).hypot(p[1] * ell)
        })
        .collect();
    let lo = radii.iter().cloned().fold(f64::MAX, f64::min);
    let hi = radii.iter().cloned().fold(0.0, f64::max);
    let margin = hi - lo; // the cell's size: a curved edge may bulge past its corners
    match (lo - margin, hi + margin) {
        (lo, _) if lo > RADIUS => 0,
        (_, hi) if hi < 0.25 * RADIUS => 0,
        (lo, hi) if lo < RADIUS && hi > RADIUS => 16,
        _ => 4,
    }
}

/// The velocity (m/s) the load adds at the coarse nodes, on level `level` (ny = 9·2^level).
pub fn load_velocity(
    sampling: Sampling,
    spreading: Spreading,
    load: Load,
    level: usize,
) -> Vec<[f64; 2]> {
    load_velocity_on(
        sampling,
        StreamSpline::Interpolating,
        spreading,
        load,
        level,
        9,
    )
}

/// [`load_velocity`] on a mesh of `nx = nx_per_ny·ny` cells (9: the paper's aspect, square
/// cells around the circle; 4: cells 2.25 times as wide as tall, as in the throat), through
/// the stream function's spline `spline` (with `Sampling::StreamFunction`).
pub fn load_velocity_on(
    sampling: Sampling,
    spline: StreamSpline,
    spreading: Spreading,
    load: Load,
    level: usize,
    nx_per_ny: usize,
) -> Vec<[f64; 2]> {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let ny = 9usize << level;
    let segments = COARSE_SEGMENTS << level;
    let mesh = QuadMesh::channel(
        &channel,
        &MeshSpec {
            nx: nx_per_ny * ny,
            ny,
        },
    );
    let settings = FluidSettings {
        density: 1000.0,
        viscosity: VISCOSITY,
        pressure: PressureSpace::P1Disc,
        viscous_form: ViscousForm::Gradient,
        inertia: Inertia::None,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: 1e-3,
        newton: NewtonSettings::default(),
        sampling,
        stream_spline: spline,
        spreading,
    };
    let mut flow = ChannelFlow::new(&mesh, settings).expect("the seed channel's fluid");
    if load == Load::TangentialKinkField {
        flow.kink_transfer = Some(KinkSettings::default());
    }
    if load == Load::TangentialKinkNormal {
        flow.kink_transfer = Some(KinkSettings {
            frame: KinkFrame::Normal {
                band: 0.5,
                decay: true,
            },
            ..KinkSettings::default()
        });
    }
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let ds = PI * RADIUS / segments as f64;
    let points: Vec<[f64; 2]> = (0..=segments)
        .map(|k| [X0 + RADIUS * theta(k).cos(), RADIUS * theta(k).sin()])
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
                Load::Tangential | Load::TangentialKinkField | Load::TangentialKinkNormal => {
                    ([-th.sin(), th.cos()], (2.0 * th).sin())
                }
                Load::TangentialCorrected => ([0.0, 0.0], 0.0),
            };
            direction.map(|c| weight * AMPLITUDE * density * c)
        })
        .collect();
    let unloaded = flow
        .solve_steady(&points, &vec![[0.0; 2]; points.len()])
        .expect("Stokes solve");
    if load == Load::TangentialCorrected {
        let cells: Vec<usize> = (0..flow.assembler.cells())
            .map(|c| subdivisions(&flow, c))
            .collect();
        flow.add_body_force_composite(&kink_bulk_load, &|c| cells[c]);
    }
    let loaded = flow.solve_steady(&points, &forces).expect("Stokes solve");
    let set = PointSet::locate(&mesh, flow.dofs(), &points).expect("points inside");
    let with = flow.transfer.sample(flow.dofs(), &set, &points, &loaded);
    let without = flow.transfer.sample(flow.dofs(), &set, &points, &unloaded);
    let stride = 1usize << level;
    (0..=COARSE_SEGMENTS)
        .map(|k| {
            [
                with[k * stride][0] - without[k * stride][0],
                with[k * stride][1] - without[k * stride][1],
            ]
        })
        .collect()
}

/// `⟨U·τ, sin 2θ⟩` over the coarse nodes (trapezoid rule in θ/π).
fn modal_projection(u: &[[f64; 2]]) -> f64 {
    (0..=COARSE_SEGMENTS)
        .map(|k| {
            let th = PI * k as f64 / COARSE_SEGMENTS as f64;
            let w = if k == 0 || k == COARSE_SEGMENTS {
                0.5
            } else {
                1.0
            } / COARSE_SEGMENTS as f64;
            w * (2.0 * th).sin() * (-th.sin() * u[k][0] + th.cos() * u[k][1])
        })
        .sum()
}

fn main() {
    println!("membrane velocity of a fixed half circle under a smooth load, steady Stokes,");
    println!("ny = 9, 18, 36, 72 with nx = 9·ny; max-norm differences between levels at the coarse nodes");
    let stream = (Sampling::StreamFunction, Spreading::Adjoint);
    let basis = (Sampling::Basis, Spreading::Basis);
    for ((sampling, spreading), load, name) in [
        (stream, Load::Normal, "stream function, normal load"),
        (stream, Load::Tangential, "stream function, tangential load"),
        (
            stream,
            Load::TangentialCorrected,
            "stream function, tangential load, kink correction",
        ),
        (
            stream,
            Load::TangentialKinkField,
            "stream function, tangential load, kink field from the nodes",
        ),
        (
            stream,
            Load::TangentialKinkNormal,
            "stream function, tangential load, kink field in the membrane's frame",
        ),
        (basis, Load::Normal, "Q2 basis, normal load"),
        (basis, Load::Tangential, "Q2 basis, tangential load"),
    ] {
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
        print!("{name}: |U|max {scale:.4e} m/s; differences");
        for (l, d) in differences.iter().enumerate() {
            match l {
                0 => print!(" {d:.3e}"),
                _ => print!(", {d:.3e} (order {:.2})", (differences[l - 1] / d).log2()),
            }
        }
        let modal: Vec<String> = levels
            .iter()
            .map(|u| format!("{:.6e}", modal_projection(u)))
            .collect();
        println!("; ⟨U·τ, sin 2θ⟩ per level {}", modal.join(", "));
    }
}
