//! The stream-function sampling through the quasi-interpolating cubic B-spline
//! (`StreamFunction::quasi_interpolating`, `capsule_fluid::stream::quasi`;
//! `coupling.stream_spline = "quasi-interpolating"`): what it reproduces, its boundary conditions, its divergence and the power
//! balance of its adjoint spreading.

mod common;

use capsule_case::mesh::QuadMesh;
use capsule_fluid::stream::StreamFunction;
use common::*;

/// `s(η̂) = (3η̂ − η̂³)/2`, odd at the axis, zero slope at the wall.
fn profile(e: f64) -> f64 {
    0.5 * (3.0 * e - e * e * e)
}

fn dprofile(e: f64) -> f64 {
    1.5 * (1.0 - e * e)
}

/// Points at index coordinates `(ξ, η)` drawn in the given ranges.
fn points_at(m: &QuadMesh, n: usize, xi: (f64, f64), eta: (f64, f64), seed: u64) -> Vec<[f64; 2]> {
    let ch = &m.channel;
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let x = (xi.0 + (xi.1 - xi.0) * rng.next()) * ch.length / m.nx as f64;
            let e = eta.0 + (eta.1 - eta.0) * rng.next();
            [x, e * ch.height(x) / m.ny as f64]
        })
        .collect()
}

#[test]
fn a_stream_function_cubic_in_the_index_coordinates_is_reproduced_from_axis_to_wall() {
    // ψ = Q g(ξ) s(η/ny), bicubic in (ξ, η), odd about the axis and of zero slope at the
    // wall: the quasi-interpolant is exact for it across the whole channel (the axis's and
    // the wall's end rules hold for it), and along it two nodes from the inlet and the
    // outlet, where the linear continuation is not exact for a cubic g.
    let ch = seed_channel();
    let m = mesh(&ch, 30, 8);
    let q = 5e-7;
    let g = |xi: f64| 1.0 + 0.02 * xi - 4e-4 * xi * xi + 3e-6 * xi * xi * xi;
    let dg = |xi: f64| 0.02 - 8e-4 * xi + 9e-6 * xi * xi;
    let k = m.nx as f64 / ch.length;
    let psi = |x: f64, y: f64| q * g(k * x) * profile(y / ch.height(x));
    let sf = StreamFunction::quasi_interpolating(&m);
    let points = points_at(&m, 200, (2.0, 28.0), (0.0, 6.0), 7);
    let got = sf.sample(&fluxes_of(&m, &psi), &points);
    let mut worst: f64 = 0.0;
    for (p, u) in points.iter().zip(&got) {
        let (x, y) = (p[0], p[1]);
        let (h, dh) = (ch.height(x), ch.slope(x));
        let e = y / h;
        let exact_u = q * g(k * x) * dprofile(e) / h;
        let exact_v = -(q * dg(k * x) * k * profile(e) - q * g(k * x) * dprofile(e) * e * dh / h);
        worst = worst.max((u[0] - exact_u).abs().max((u[1] - exact_v).abs()));
    }
    let scale = 1.5 * q / ch.h0;
    assert!(worst < 1e-12 * scale, "worst error {worst:e} of {scale:e}");
    // Up to the wall too: the wall's end rule (zero slope, the wall's value) is exact for a
    // cubic that meets it, as s does (s′(1) = 0).
    let near_wall = points_at(&m, 100, (2.0, 28.0), (6.0, 8.0), 8);
    let got = sf.sample(&fluxes_of(&m, &psi), &near_wall);
    let mut worst_wall: f64 = 0.0;
    for (p, u) in near_wall.iter().zip(&got) {
        let (x, y) = (p[0], p[1]);
        let (h, dh) = (ch.height(x), ch.slope(x));
        let e = y / h;
        let exact_u = q * g(k * x) * dprofile(e) / h;
        let exact_v = -(q * dg(k * x) * k * profile(e) - q * g(k * x) * dprofile(e) * e * dh / h);
        worst_wall = worst_wall.max((u[0] - exact_u).abs().max((u[1] - exact_v).abs()));
    }
    assert!(
        worst_wall < 1e-12 * scale,
        "near the wall {worst_wall:e} of {scale:e}"
    );
}

#[test]
fn no_velocity_on_the_wall_and_no_flow_across_the_axis() {
    let ch = seed_channel();
    let m = mesh(&ch, 24, 6);
    let (nx, ny) = (m.nx, m.ny);
    let q = 0.37;
    let mut rng = Rng(99);
    // ψ at the vertices: random inside, 0 on the axis, q on the wall; its edge fluxes.
    let psi: Vec<Vec<f64>> = (0..=nx)
        .map(|_| {
            (0..=ny)
                .map(|j| match j {
                    0 => 0.0,
                    j if j == ny => q,
                    _ => q * rng.next(),
                })
                .collect()
        })
        .collect();
    let fluxes: Vec<f64> = (0..=nx)
        .flat_map(|i| {
            (0..ny)
                .map(|k| psi[i][k + 1] - psi[i][k])
                .collect::<Vec<_>>()
        })
        .collect();
    let sf = StreamFunction::quasi_interpolating(&m);
    let xs: Vec<f64> = (0..40)
        .map(|i| (0.01 + 0.98 * i as f64 / 39.0) * ch.length)
        .collect();
    let wall: Vec<[f64; 2]> = xs.iter().map(|&x| [x, ch.height(x)]).collect();
    let axis: Vec<[f64; 2]> = xs.iter().map(|&x| [x, 0.0]).collect();
    let scale = sf
        .sample(&fluxes, &points_at(&m, 50, (0.0, 24.0), (0.0, 6.0), 3))
        .iter()
        .map(|u| u[0].abs().max(u[1].abs()))
        .fold(0.0, f64::max);
    for (x, u) in xs.iter().zip(sf.sample(&fluxes, &wall)) {
        assert!(
            u[0].abs().max(u[1].abs()) < 1e-12 * scale,
            "{u:?} on the wall at x = {x:e}"
        );
    }
    for (x, u) in xs.iter().zip(sf.sample(&fluxes, &axis)) {
        assert!(
            u[1].abs() < 1e-12 * scale,
            "v = {:e} on the axis at x = {x:e}",
            u[1]
        );
    }
}

#[test]
fn the_sampled_field_is_divergence_free_and_its_spreading_is_its_transpose() {
    let ch = seed_channel();
    let m = mesh(&ch, 30, 6);
    let mut rng = Rng(2024);
    let fluxes: Vec<f64> = (0..(m.nx + 1) * m.ny).map(|_| rng.next() - 0.5).collect();
    let sf = StreamFunction::quasi_interpolating(&m);
    // Divergence by central differences at points inside cells (the field is C² inside a
    // cell, so the differences' error is O(δ²)).
    let points = points_at(&m, 60, (0.5, 29.5), (0.3, 5.7), 5);
    let d = 1e-9;
    let mut worst: f64 = 0.0;
    let mut grad: f64 = 0.0;
    for p in &points {
        let s = sf.sample(
            &fluxes,
            &[
                [p[0] + d, p[1]],
                [p[0] - d, p[1]],
                [p[0], p[1] + d],
                [p[0], p[1] - d],
            ],
        );
        let (du_dx, dv_dy) = (
            (s[0][0] - s[1][0]) / (2.0 * d),
            (s[2][1] - s[3][1]) / (2.0 * d),
        );
        worst = worst.max((du_dx + dv_dy).abs());
        grad = grad.max(du_dx.abs()).max(dv_dy.abs());
    }
    assert!(
        worst < 1e-5 * grad,
        "divergence {worst:e} against gradients {grad:e}"
    );
    // Σ F·U = f̄·flux for any forces and fluxes.
    let forces: Vec<[f64; 2]> = (0..points.len())
        .map(|_| [rng.next() - 0.5, rng.next() - 0.5])
        .collect();
    let u = sf.sample(&fluxes, &points);
    let power: f64 = forces
        .iter()
        .zip(&u)
        .map(|(f, u)| f[0] * u[0] + f[1] * u[1])
        .sum();
    let loads = sf.spread(&points, &forces);
    let dual: f64 = loads.iter().zip(&fluxes).map(|(a, b)| a * b).sum();
    assert!(
        (power - dual).abs() <= 1e-12 * power.abs().max(dual.abs()),
        "Σ F·U = {power}, f̄·flux = {dual}"
    );
}
