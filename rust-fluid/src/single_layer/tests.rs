//! The single layer against the Stokes equations and against exact solutions on a circle.

use super::*;

const MU: f64 = 1.0e-3;

/// A circle of radius `a` at `c`, `n` nodes, loaded by `load(θ)` (N/m²).
fn circle(c: [f64; 2], a: f64, n: usize, load: &dyn Fn(f64) -> [f64; 2]) -> LoadedPolygon {
    let th: Vec<f64> = (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).collect();
    LoadedPolygon {
        points: th
            .iter()
            .map(|t| [c[0] + a * t.cos(), c[1] + a * t.sin()])
            .collect(),
        density: th.iter().map(|&t| load(t)).collect(),
    }
}

/// A lopsided load with a net force, on an ellipse-like polygon.
fn lopsided() -> SingleLayer {
    let n = 40;
    let mut p = circle([0.0, 0.0], 1.0e-4, n, &|t| {
        [1.0 + 0.3 * t.sin(), -0.5 + t.cos()]
    });
    for x in &mut p.points {
        x[1] *= 0.6;
    }
    SingleLayer::new(vec![p], MU)
}

/// The fluid inside a circle of radius R around the load feels `∫ f ds` from it and
/// `∮ σ·n` from outside: their sum is zero (Stokes flow has no inertia). Checks the signs and
/// factors of the velocity gradient (`4πμ`) and of the pressure (`2π`) together.
#[test]
fn the_traction_on_a_surrounding_circle_balances_the_net_load() {
    let sl = lopsided();
    let poly = &sl.polygons()[0];
    let n = poly.points.len();
    // Net load of the piecewise-linear density: Σ_k f_k (ℓ_{k−1} + ℓ_k)/2.
    let mut net = [0.0; 2];
    for k in 0..n {
        let (a, b) = (poly.points[k], poly.points[(k + 1) % n]);
        let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        for i in 0..2 {
            net[i] += 0.5 * l * (poly.density[k][i] + poly.density[(k + 1) % n][i]);
        }
    }
    let r = 3.0e-4;
    let m = 400;
    let mut traction = [0.0; 2];
    for q in 0..m {
        let t = 2.0 * PI * (q as f64 + 0.5) / m as f64;
        let nrm = [t.cos(), t.sin()];
        let f = sl.field([r * nrm[0], r * nrm[1]]);
        let g = f.gradient;
        for i in 0..2 {
            let mut s = -f.pressure * nrm[i];
            for j in 0..2 {
                s += MU * (g[i][j] + g[j][i]) * nrm[j];
            }
            traction[i] += s * r * 2.0 * PI / m as f64;
        }
    }
    let scale = net[0].hypot(net[1]);
    assert!(scale > 1.0e-5, "the test load needs a net force");
    for i in 0..2 {
        assert!(
            (traction[i] + net[i]).abs() < 1.0e-9 * scale,
            "component {i}: traction {:e}, net load {:e}",
            traction[i],
            net[i]
        );
    }
}

/// Off the membrane the field solves Stokes: `∇·u = 0`, `μΔu = ∇p`, and its gradient is the
/// derivative of its velocity (central differences).
#[test]
fn off_the_membrane_the_field_solves_stokes() {
    let sl = lopsided();
    let h = 1.0e-7;
    for x in [[2.0e-4, 0.3e-4], [-0.5e-4, 1.2e-4], [0.2e-4, 0.1e-4]] {
        let f = sl.field(x);
        let u = |dx: f64, dy: f64| sl.field([x[0] + dx, x[1] + dy]);
        let (ux_p, ux_m, uy_p, uy_m) = (u(h, 0.0), u(-h, 0.0), u(0.0, h), u(0.0, -h));
        let umag = f.velocity[0].hypot(f.velocity[1]);
        let gmag = f
            .gradient
            .iter()
            .flatten()
            .fold(0.0f64, |m, g| m.max(g.abs()));
        for i in 0..2 {
            let dx = (ux_p.velocity[i] - ux_m.velocity[i]) / (2.0 * h);
            let dy = (uy_p.velocity[i] - uy_m.velocity[i]) / (2.0 * h);
            assert!(
                (dx - f.gradient[i][0]).abs() < 1e-6 * gmag,
                "∂u{i}/∂x at {x:?}"
            );
            assert!(
                (dy - f.gradient[i][1]).abs() < 1e-6 * gmag,
                "∂u{i}/∂y at {x:?}"
            );
            let lap = (ux_p.gradient[i][0] - ux_m.gradient[i][0] + uy_p.gradient[i][1]
                - uy_m.gradient[i][1])
                / (2.0 * h);
            let dp = if i == 0 {
                (ux_p.pressure - ux_m.pressure) / (2.0 * h)
            } else {
                (uy_p.pressure - uy_m.pressure) / (2.0 * h)
            };
            assert!(
                (MU * lap - dp).abs() < 1e-5 * dp.abs().max(MU * gmag / 1e-4),
                "momentum {i} at {x:?}: μΔu {:e}, ∇p {:e}",
                MU * lap,
                dp
            );
        }
        let div = f.gradient[0][0] + f.gradient[1][1];
        assert!(div.abs() < 1e-12 * gmag, "∇·u = {div:e} at {x:?}");
        assert!(umag > 0.0);
    }
}

/// A uniform tangential load `A τ` on a circle of radius `a` turns the inside rigidly and
/// the outside as `C/r`; the shear-stress jump `A` gives `u_θ(a) = A a/(2μ)`. The node
/// velocities converge to it at second order in the segment length (the polygon and the
/// linear density); the exact endpoint integrals are what make that hold.
#[test]
fn a_uniform_tangential_load_turns_the_circle_at_a_a_over_two_mu() {
    let (a, amp) = (1.0e-4, 0.7);
    let exact = amp * a / (2.0 * MU);
    let mut errors = Vec::new();
    for n in [32usize, 64, 128] {
        let p = circle([0.3e-4, -0.2e-4], a, n, &|t| {
            [-amp * t.sin(), amp * t.cos()]
        });
        let sl = SingleLayer::new(vec![p], MU);
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let t = 2.0 * PI * k as f64 / n as f64;
            let u = sl.velocity_at_node(0, k);
            let ut = -u[0] * t.sin() + u[1] * t.cos();
            let un = u[0] * t.cos() + u[1] * t.sin();
            worst = worst.max((ut - exact).abs()).max(un.abs());
        }
        errors.push(worst / exact);
    }
    assert!(errors[2] < 1.0e-3, "errors {errors:?}");
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "order {order}, errors {errors:?}"
        );
    }
}

/// A uniform normal load `f0 n` on a circle moves nothing (the velocity vanishes to the
/// quadrature's order) and makes the Laplace jump `p_in − p_out = −f0`.
#[test]
fn a_uniform_normal_load_only_makes_the_pressure_jump() {
    let (a, f0) = (1.0e-4, -2.0);
    let n = 128;
    let p = circle([0.0, 0.0], a, n, &|t| [f0 * t.cos(), f0 * t.sin()]);
    let sl = SingleLayer::new(vec![p], MU);
    let scale = f0.abs() * a / MU;
    for k in [0, 17, 64] {
        let u = sl.velocity_at_node(0, k);
        assert!(u[0].hypot(u[1]) < 2e-4 * scale, "node {k}: {u:?}");
    }
    let inside = sl.field([0.2 * a, -0.1 * a]).pressure;
    let outside = sl.field([2.5 * a, 0.4 * a]).pressure;
    assert!(
        ((inside - outside) + f0).abs() < 1e-3 * f0.abs(),
        "jump {:e}, expected {:e}",
        inside - outside,
        -f0
    );
    let far = sl.field([6.0 * a, 0.0]);
    assert!(far.velocity[0].hypot(far.velocity[1]) < 1e-4 * scale);
}
