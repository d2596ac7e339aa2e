//! The sharp-interface reference (`ChannelFlow::solve_sharp`, `solver::sharp`): a fixed
//! half circle carrying a smooth line load in the seed channel, steady Stokes.
//!
//! - Under a tangential load its membrane velocity agrees with the kink-free solve of
//!   `examples/interface_order.rs` (a different method: the kink taken out of the unknown
//!   and the remainder's bulk load on composite quadrature), whose limit, 1.13322e-5 m/s, is
//!   recorded in docs/STUDIES.md §3; the immersed boundary is 8.9 % low there on ny = 18.
//! - The pressure it adds at the inlet is the reciprocal theorem's `−∫ f·u0 ds / Q`
//!   (u0 the single-phase flow, Q its flux): a check of the pressure, the outlet traction
//!   and the signs that needs no other solver.
//! - Its smooth part converges at high order under mesh refinement.

mod common;

use capsule_case::case::ViscousForm;
use capsule_case::case::{Inertia, Sampling, Spreading};
use capsule_fluid::single_layer::{LoadedPolygon, SingleLayer};
use capsule_fluid::solver::sharp::SharpSolution;
use capsule_fluid::{ChannelFlow, PressureSpace};
use std::f64::consts::PI;

const AMPLITUDE: f64 = 1e-3;

#[derive(Clone, Copy)]
enum Load {
    Normal,
    Tangential,
    None,
}

/// The half circle of radius `r` at `(x0, 0)` with `segments` segments, mirrored into a closed
/// polygon; returns the layer and the half ring's nodes as `(0, k)`.
fn circle(x0: f64, r: f64, segments: usize, load: Load) -> (SingleLayer, Vec<(usize, usize)>) {
    let n = 2 * segments;
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let points = (0..n)
        .map(|k| [x0 + r * theta(k).cos(), r * theta(k).sin()])
        .collect();
    let density = (0..n)
        .map(|k| {
            let th = theta(k);
            let (dir, a) = match load {
                Load::Normal => ([th.cos(), th.sin()], (2.0 * th).cos()),
                Load::Tangential => ([-th.sin(), th.cos()], (2.0 * th).sin()),
                Load::None => ([0.0, 0.0], 0.0),
            };
            dir.map(|c| AMPLITUDE * a * c)
        })
        .collect();
    let layer = SingleLayer::new(vec![LoadedPolygon { points, density }], 1e-3);
    (layer, (0..=segments).map(|k| (0, k)).collect())
}

fn flow(ny: usize) -> ChannelFlow {
    let channel = common::seed_channel();
    let mesh = common::mesh(&channel, 9 * ny, ny);
    let mut s = common::settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::None);
    s.sampling = Sampling::StreamFunction;
    s.spreading = Spreading::Adjoint;
    ChannelFlow::new(&mesh, s).expect("the seed channel's fluid")
}

fn solve(flow: &mut ChannelFlow, x0: f64, r: f64, segments: usize, load: Load) -> SharpSolution {
    let (layer, nodes) = circle(x0, r, segments, load);
    flow.solve_sharp(&layer, &nodes).expect("sharp solve")
}

/// The velocity the load adds at the nodes, and its inlet pressure.
fn added(
    flow: &mut ChannelFlow,
    x0: f64,
    r: f64,
    segments: usize,
    load: Load,
) -> (Vec<[f64; 2]>, f64) {
    let with = solve(flow, x0, r, segments, load);
    let without = solve(flow, x0, r, segments, Load::None);
    let u = with
        .velocities
        .iter()
        .zip(&without.velocities)
        .map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
        .collect();
    (u, with.inlet_pressure - without.inlet_pressure)
}

/// `⟨U·τ, sin 2θ⟩` (trapezoid in θ/π), as `examples/interface_order.rs` defines it.
fn modal(u: &[[f64; 2]]) -> f64 {
    let s = u.len() - 1;
    (0..=s)
        .map(|k| {
            let th = PI * k as f64 / s as f64;
            let w = if k == 0 || k == s { 0.5 } else { 1.0 } / s as f64;
            w * (2.0 * th).sin() * (-th.sin() * u[k][0] + th.cos() * u[k][1])
        })
        .sum()
}

#[test]
fn the_tangential_mobility_agrees_with_the_kink_free_solve() {
    // The kink-free limit of docs/STUDIES.md §3 (ny = 36 and 72 agree to 6e-5 relative).
    let reference = 1.13322e-5;
    for (ny, tolerance) in [(9, 2e-3), (18, 1e-3)] {
        let mut f = flow(ny);
        let (u, _) = added(&mut f, 0.75e-3, 0.2e-3, 80 * ny / 9, Load::Tangential);
        let p = modal(&u);
        let error = p / reference - 1.0;
        println!("ny = {ny}: ⟨U·τ, sin 2θ⟩ = {p:.6e}, {error:+.2e} against the kink-free limit");
        assert!(error.abs() < tolerance, "ny = {ny}: {p:e} vs {reference:e}");
    }
}

/// Reciprocal theorem (Stokes, the same Dirichlet data for u0 and the loaded flow, both
/// traction-free at the outlet): `∫_in p' u0 dy = −∫_Γ f·u0 ds`, with p' the pressure the
/// load adds. The circle sits at x = 1.5 mm, three inlet heights from the inlet, where p'
/// is uniform across it to ~1e-5, so the flux-weighted mean is the mean.
#[test]
fn the_inlet_pressure_is_the_reciprocal_theorems() {
    let (x0, r, segments) = (1.5e-3, 0.15e-3, 120);
    let mut f = flow(18);
    let base = solve(&mut f, x0, r, segments, Load::None).velocities;
    let q = 1e-3 * 0.5e-3; // V̄ Hs, the half channel's flux
    for load in [Load::Normal, Load::Tangential] {
        let (_, dp) = added(&mut f, x0, r, segments, load);
        let (layer, nodes) = circle(x0, r, segments, load);
        let poly = &layer.polygons()[0];
        let ds = PI * r / segments as f64;
        let work: f64 = nodes
            .iter()
            .zip(&base)
            .map(|(&(_, k), u0)| {
                let w = if k == 0 || k == segments { 0.5 } else { 1.0 } * ds;
                w * (poly.density[k][0] * u0[0] + poly.density[k][1] * u0[1])
            })
            .sum();
        let expected = -work / q;
        println!("inlet pressure added {dp:.6e} Pa, reciprocal theorem {expected:.6e} Pa");
        assert!(
            expected.abs() > 1e-6,
            "the test load must do work on the base flow"
        );
        assert!(
            (dp - expected).abs() < 4e-4 * expected.abs(),
            "{dp:e} vs {expected:e}"
        );
    }
}

/// The smooth part converges fast: the membrane velocity of a normal load converges at an
/// order above 2.2 (2.5 measured: the Q2 sampling of the smooth part) and changes by less
/// than 1e-4 between ny = 18 and 36, where the stream-function immersed boundary's changes by
/// 3.4e-3 (docs/STUDIES.md §3, "Where the first order comes from").
#[test]
fn the_membrane_velocity_converges_under_refinement() {
    let segments = 160;
    let levels: Vec<Vec<[f64; 2]>> = [9, 18, 36]
        .iter()
        .map(|&ny| added(&mut flow(ny), 0.75e-3, 0.2e-3, segments, Load::Normal).0)
        .collect();
    let scale = levels[2]
        .iter()
        .map(|u| u[0].hypot(u[1]))
        .fold(0.0, f64::max);
    let diff = |a: &[[f64; 2]], b: &[[f64; 2]]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1]))
            .fold(0.0, f64::max)
            / scale
    };
    let (d1, d2) = (diff(&levels[1], &levels[0]), diff(&levels[2], &levels[1]));
    println!(
        "differences {d1:.3e}, {d2:.3e} (order {:.2})",
        (d1 / d2).log2()
    );
    assert!((d1 / d2).log2() > 2.2, "{d1:e}, {d2:e}");
    assert!(d2 < 1e-4, "{d2:e}");
}
