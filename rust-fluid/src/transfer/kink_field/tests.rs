//! The kink field against finite differences and its defining jump condition.

use super::*;
use std::f64::consts::PI;

pub(super) const MU: f64 = 1e-3;
const XC: f64 = 0.75e-3;

/// An ellipse-like half ring `r = a(1 + 0.15 cos 2θ)` about (XC, 0) under the tangential
/// load `f_τ = A sin 2θ (1 + 0.3 cos θ)` plus a normal one, as nodal forces.
pub(super) fn ring(n: usize) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let a = 0.2e-3;
    let radius = |t: f64| a * (1.0 + 0.15 * (2.0 * t).cos());
    let points: Vec<[f64; 2]> = (0..=n)
        .map(|k| {
            let t = PI * k as f64 / n as f64;
            [XC + radius(t) * t.cos(), radius(t) * t.sin()]
        })
        .collect();
    let forces = (0..=n)
        .map(|k| {
            if k == 0 || k == n {
                return [0.0; 2];
            }
            let (p, q) = (points[k - 1], points[k + 1]);
            let len = (q[0] - p[0]).hypot(q[1] - p[1]);
            let tau = [(q[0] - p[0]) / len, (q[1] - p[1]) / len];
            let t = PI * k as f64 / n as f64;
            let ds = 0.5
                * ((points[k][0] - p[0]).hypot(points[k][1] - p[1])
                    + (q[0] - points[k][0]).hypot(q[1] - points[k][1]));
            let ft = 1e-3 * (2.0 * t).sin() * (1.0 + 0.3 * t.cos());
            let fnorm = 2e-3 * (2.0 * t).cos();
            [
                ds * (ft * tau[0] + fnorm * tau[1]),
                ds * (ft * tau[1] - fnorm * tau[0]),
            ]
        })
        .collect();
    (points, forces)
}

#[test]
fn the_jet_matches_finite_differences_of_the_stream_function() {
    let (points, forces) = ring(80);
    let (field, _) =
        KinkField::from_membrane(&points, &forces, MU, KinkSettings::default(), &|_| 0.0).unwrap();
    let h = 1e-8;
    for &(x, y) in &[(0.861e-3, 0.1e-3), (0.62e-3, 0.083e-3), (0.74e-3, 0.151e-3)] {
        let jet = field.stream_jet(x, y);
        let psi = |x: f64, y: f64| field.stream_jet(x, y).v;
        let dx = (psi(x + h, y) - psi(x - h, y)) / (2.0 * h);
        let dy = (psi(x, y + h) - psi(x, y - h)) / (2.0 * h);
        let scale = jet.d[0].abs().max(jet.d[1].abs());
        assert!(scale > 0.0, "the point ({x}, {y}) is in the band");
        assert!(
            (jet.d[0] - dx).abs() < 1e-5 * scale && (jet.d[1] - dy).abs() < 1e-5 * scale,
            "gradient {:?} vs ({dx}, {dy})",
            jet.d
        );
        // (The points are off the knots' rays: the spline's third derivative jumps there.)
        // Hessian and third derivatives: finite differences of the jet's lower orders.
        let g = |x: f64, y: f64| field.stream_jet(x, y).d;
        let hs = |x: f64, y: f64| field.stream_jet(x, y).h;
        let hscale = jet.h.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let tscale = jet
            .t
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let steps = [[h, 0.0], [0.0, h]];
        for (k, s) in steps.iter().enumerate() {
            let (gp, gm) = (g(x + s[0], y + s[1]), g(x - s[0], y - s[1]));
            let (hp, hm) = (hs(x + s[0], y + s[1]), hs(x - s[0], y - s[1]));
            for i in 0..2 {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                assert!((jet.h[i][k] - fd).abs() < 1e-5 * hscale, "h[{i}][{k}]");
                for j in 0..2 {
                    let fd = (hp[i][j] - hm[i][j]) / (2.0 * h);
                    assert!(
                        (jet.t[i][j][k] - fd).abs() < 1e-5 * tscale,
                        "t[{i}][{j}][{k}] at ({x}, {y}): {} vs {fd}, scale {tscale}",
                        jet.t[i][j][k]
                    );
                }
            }
        }
    }
}

#[test]
fn the_field_carries_the_nodal_tangential_load_and_vanishes_on_the_membrane() {
    let n = 80;
    let (points, forces) = ring(n);
    let (field, normal) =
        KinkField::from_membrane(&points, &forces, MU, KinkSettings::default(), &|_| 0.0).unwrap();
    for k in 1..n {
        let (p, q) = (points[k - 1], points[k + 1]);
        let len = (q[0] - p[0]).hypot(q[1] - p[1]);
        let tau = [(q[0] - p[0]) / len, (q[1] - p[1]) / len];
        let g = forces[k][0] * tau[0] + forces[k][1] * tau[1];
        // What is left is normal to the chord.
        assert!((normal[k][0] * tau[0] + normal[k][1] * tau[1]).abs() < 1e-18);
        let theta = (points[k][1]).atan2(points[k][0] - field.xc);
        let ft = field.tangential_density(theta);
        let ds = 0.5
            * ((points[k][0] - p[0]).hypot(points[k][1] - p[1])
                + (q[0] - points[k][0]).hypot(q[1] - points[k][1]));
        assert!(
            (ft - g / ds).abs() < 1e-9 * (g / ds).abs().max(1e-3),
            "node {k}: {ft} vs {}",
            g / ds
        );
    }
    // μ ∂u_J/∂n just inside the membrane is f_τ τ; u_J is zero on it and outside.
    for &theta in &[0.4, 1.1, 2.0, 2.7] {
        let x = field.membrane_point(theta);
        let xp = field.membrane_point(theta + 1e-6);
        let xm = field.membrane_point(theta - 1e-6);
        let t = [xp[0] - xm[0], xp[1] - xm[1]];
        let tl = t[0].hypot(t[1]);
        let tau = [t[0] / tl, t[1] / tl];
        let nrm = [tau[1], -tau[0]]; // outward for increasing θ
        let eps = 1e-8;
        let at = |d: f64| field.velocity(x[0] + d * nrm[0], x[1] + d * nrm[1]);
        let (u1, u2) = (at(-eps), at(-2.0 * eps));
        // One-sided second-order derivative at the membrane (u_J = 0 there).
        let du = [
            (4.0 * u1[0] - u2[0]) / (-2.0 * eps),
            (4.0 * u1[1] - u2[1]) / (-2.0 * eps),
        ];
        let expected = field.tangential_density(theta) / MU;
        for d in 0..2 {
            assert!(
                (du[d] - expected * tau[d]).abs() < 1e-4 * expected.abs(),
                "θ = {theta}: ∂u/∂n {du:?} vs {expected}·τ {tau:?}"
            );
        }
        let outside = field.velocity(x[0] + eps * nrm[0], x[1] + eps * nrm[1]);
        assert_eq!(outside, [0.0, 0.0]);
    }
}

#[test]
fn the_bulk_load_is_the_viscous_term_of_the_field() {
    let (points, forces) = ring(80);
    let (field, _) =
        KinkField::from_membrane(&points, &forces, MU, KinkSettings::default(), &|_| 0.0).unwrap();
    let h = 1e-7;
    for &(x, y) in &[(0.861e-3, 0.1e-3), (0.62e-3, 0.083e-3), (0.74e-3, 0.151e-3)] {
        let u = |x, y| field.velocity(x, y);
        let f = field.bulk_load(x, y);
        let scale = f[0].abs().max(f[1].abs());
        for d in 0..2 {
            let lap = (u(x + h, y)[d] + u(x - h, y)[d] + u(x, y + h)[d] + u(x, y - h)[d]
                - 4.0 * u(x, y)[d])
                / (h * h);
            assert!(
                (f[d] - MU * lap).abs() < 1e-4 * scale,
                "{d}: {} vs {}",
                f[d],
                MU * lap
            );
        }
    }
}

#[test]
fn polar_jets_match_finite_differences() {
    let (x, y, h) = (0.85e-3, 0.1e-3, 1e-9);
    let (r, th) = polar(x, y, XC);
    for (name, jet, k) in [("r", r, 0usize), ("θ", th, 1)] {
        let pick = |x: f64, y: f64| {
            let p = polar(x, y, XC);
            if k == 0 {
                p.0
            } else {
                p.1
            }
        };
        let tscale = jet
            .t
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (c, s) in [[h, 0.0], [0.0, h]].iter().enumerate() {
            let (a, b) = (pick(x + s[0], y + s[1]), pick(x - s[0], y - s[1]));
            for i in 0..2 {
                for j in 0..2 {
                    let fd = (a.h[i][j] - b.h[i][j]) / (2.0 * h);
                    assert!(
                        (jet.t[i][j][c] - fd).abs() < 1e-6 * tscale,
                        "{name} t[{i}][{j}][{c}]: {} vs {fd}",
                        jet.t[i][j][c]
                    );
                }
            }
        }
    }
}

#[test]
fn the_triangle_rule_is_exact_to_degree_four_and_the_clip_keeps_the_positive_part() {
    let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
    for a in 0..=4u32 {
        for b in 0..=(4 - a) {
            // ∫ x^a y^b over the unit right triangle = a! b! / (a + b + 2)!.
            let exact = fact(a) * fact(b) / fact(a + b + 2);
            let rule: f64 = crate::quadrature::TRIANGLE_RULE
                .iter()
                .map(|(l, w)| 0.5 * w * l[1].powi(a as i32) * l[2].powi(b as i32))
                .sum();
            assert!(
                (rule - exact).abs() < 1e-14,
                "x^{a} y^{b}: {rule} vs {exact}"
            );
        }
    }
    // φ = x + y − ½ on the unit right triangle: the part φ > 0 has area ½ − ⅛.
    let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let parts = clip_positive(tri, [-0.5, 0.5, 0.5]);
    let area: f64 = parts
        .iter()
        .map(|t| {
            0.5 * ((t[1][0] - t[0][0]) * (t[2][1] - t[0][1])
                - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]))
                .abs()
        })
        .sum();
    assert!((area - 0.375).abs() < 1e-15, "clipped area {area}");
    assert!(clip_positive(tri, [-1.0, -1.0, -0.5]).is_empty());
    assert_eq!(clip_positive(tri, [1.0, 0.0, 2.0]).len(), 1);
}
