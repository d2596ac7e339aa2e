//! The membrane frame's projection and the normal-frame kink field against finite
//! differences and their defining conditions (`frame`, `normal`).

use super::tests::{ring, MU};
use super::*;

/// Every first, second and third derivative of `jet` against central differences of the
/// lower orders of `at` (relative to each order's largest entry).
fn check_jet(name: &str, jet: Jet, at: &dyn Fn(f64, f64) -> Jet, x: f64, y: f64, h: f64, tol: f64) {
    let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let dscale = scale(&jet.d);
    let hscale = scale(&jet.h.concat());
    let tscale = scale(&jet.t.concat().concat());
    assert!(
        dscale > 0.0 && hscale > 0.0 && tscale > 0.0,
        "{name}: a zero jet at ({x}, {y})"
    );
    for (k, s) in [[h, 0.0], [0.0, h]].iter().enumerate() {
        let (p, m) = (at(x + s[0], y + s[1]), at(x - s[0], y - s[1]));
        let fd = (p.v - m.v) / (2.0 * h);
        assert!(
            (jet.d[k] - fd).abs() < tol * dscale,
            "{name} d[{k}]: {} vs {fd}",
            jet.d[k]
        );
        for i in 0..2 {
            let fd = (p.d[i] - m.d[i]) / (2.0 * h);
            assert!(
                (jet.h[i][k] - fd).abs() < tol * hscale,
                "{name} h[{i}][{k}]: {} vs {fd}",
                jet.h[i][k]
            );
            for j in 0..2 {
                let fd = (p.h[i][j] - m.h[i][j]) / (2.0 * h);
                assert!(
                    (jet.t[i][j][k] - fd).abs() < tol * tscale,
                    "{name} t[{i}][{j}][{k}] at ({x}, {y}): {} vs {fd}",
                    jet.t[i][j][k]
                );
            }
        }
    }
}

#[test]
fn the_chain_rule_of_a_function_of_two_jets_matches_direct_composition() {
    let (a, b) = jet::polar(0.85e-3, 0.1e-3, 0.75e-3);
    let a = a.scale(1e4); // r in units of 0.1 mm
    let (sa, ca, eb) = (a.v.sin(), a.v.cos(), b.v.exp());
    let direct = a.compose([sa, ca, -sa, -ca]).mul(&b.compose([eb; 4]));
    let mut g = Jet::constant(sa * eb);
    g.d = [ca * eb, sa * eb];
    g.h = [[-sa * eb, ca * eb], [ca * eb, sa * eb]];
    g.t = [
        [[-ca * eb, -sa * eb], [-sa * eb, ca * eb]],
        [[-sa * eb, ca * eb], [ca * eb, sa * eb]],
    ];
    let chained = g.chain(&a, &b);
    let all = |j: &Jet| {
        let mut v = vec![j.v];
        v.extend(j.d);
        v.extend(j.h.concat());
        v.extend(j.t.concat().concat());
        v
    };
    for (p, q) in all(&chained).iter().zip(all(&direct)) {
        assert!((p - q).abs() < 1e-9 * q.abs().max(1.0), "{p} vs {q}");
    }
}

#[test]
fn the_projection_finds_the_foot_point_and_its_jets_match_finite_differences() {
    let (points, _) = ring(80);
    let frame = Frame::new(&points);
    assert_eq!(frame.orient, 1.0, "the ring runs counter-clockwise");
    for &(x, y) in &[
        (0.861e-3, 0.1e-3),
        (0.62e-3, 0.083e-3),
        (0.74e-3, 0.151e-3),
        (0.93e-3, 0.01e-3),
    ] {
        let (t, d) = frame.project(x, y).expect("a foot point");
        let (cx, cy) = frame.eval(t);
        // The foot point: the offset is along the normal, of length |d|.
        let (ex, ey) = (x - cx[0], y - cy[0]);
        let speed = cx[1].hypot(cy[1]);
        assert!((ex * cx[1] + ey * cy[1]).abs() < 1e-12 * speed * 1e-3);
        assert!((ex.hypot(ey) - d.abs()).abs() < 1e-15);
        assert!(d < 0.0, "({x}, {y}) is inside");
        let (tj, dj) = frame.project_jet(x, y, t);
        let t_at = |x: f64, y: f64| {
            let (t, _) = frame.project(x, y).unwrap();
            frame.project_jet(x, y, t).0
        };
        let d_at = |x: f64, y: f64| {
            let (t, _) = frame.project(x, y).unwrap();
            frame.project_jet(x, y, t).1
        };
        check_jet("t", tj, &t_at, x, y, 1e-9, 1e-5);
        check_jet("d", dj, &d_at, x, y, 1e-9, 1e-5);
        // ∇d is the unit outward normal.
        assert!((dj.d[0].hypot(dj.d[1]) - 1.0).abs() < 1e-12);
    }
}

type Nodal = Vec<[f64; 2]>;

/// The field of the test ring, its nodes, nodal forces and the forces left as point forces.
fn field(decay: bool) -> (NormalField, Nodal, Nodal, Nodal) {
    let (points, forces) = ring(80);
    let (f, normal) = NormalField::from_membrane(&points, &forces, MU, 0.0, 0.5, decay).unwrap();
    (f, points, forces, normal)
}

#[test]
fn the_normal_field_carries_the_tangential_load_and_vanishes_on_the_membrane() {
    for decay in [true, false] {
        let (field, points, forces, normal) = field(decay);
        let frame = field.frame();
        let n = points.len();
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for k in 1..n - 1 {
            let (x, y) = frame.eval(frame.knots[k]);
            let s = x[1].hypot(y[1]);
            let tau = [x[1] / s, y[1] / s];
            // Without smoothing the tangential load is carried but for what the sine series
            // of the nodal loads on chords of unequal length misses (7e-5 of the largest).
            let left = normal[k][0] * tau[0] + normal[k][1] * tau[1];
            let g = forces[k][0] * tau[0] + forces[k][1] * tau[1];
            worst = worst.max(left.abs());
            largest = largest.max(g.abs());
        }
        println!(
            "decay {decay}: tangential load left {:.2e} of the largest",
            worst / largest
        );
        assert!(worst < 3e-4 * largest, "{worst} of {largest} left");
        for &t in &[0.05e-3, 0.2e-3, 0.35e-3, 0.5e-3] {
            let (x, y) = frame.eval(t);
            let s = x[1].hypot(y[1]);
            let tau = [x[1] / s, y[1] / s];
            let nrm = [tau[1], -tau[0]]; // outward (counter-clockwise ring)
            let eps = 1e-8;
            let at = |d: f64| field.velocity(x[0] + d * nrm[0], y[0] + d * nrm[1]);
            let (u1, u2) = (at(-eps), at(-2.0 * eps));
            let du = [
                (4.0 * u1[0] - u2[0]) / (-2.0 * eps),
                (4.0 * u1[1] - u2[1]) / (-2.0 * eps),
            ];
            let expected = field.tangential_density(t) / MU;
            assert!(expected.abs() > 1e-3, "a loaded point");
            for c in 0..2 {
                assert!(
                    (du[c] - expected * tau[c]).abs() < 1e-4 * expected.abs(),
                    "decay {decay}, t = {t}: ∂u/∂n {du:?} vs {expected}·τ {tau:?}"
                );
            }
            assert_eq!(at(eps), [0.0, 0.0], "zero outside");
        }
    }
}

#[test]
fn the_normal_fields_jets_and_bulk_load_match_finite_differences() {
    for decay in [true, false] {
        let (field, ..) = field(decay);
        for &(x, y) in &[(0.861e-3, 0.1e-3), (0.62e-3, 0.083e-3), (0.74e-3, 0.151e-3)] {
            let jet = field.stream_jet(x, y);
            check_jet("ψ", jet, &|x, y| field.stream_jet(x, y), x, y, 1e-9, 1e-5);
            let h = 1e-7;
            let u = |x, y| field.velocity(x, y);
            let f = field.bulk_load_continued(x, y);
            let scale = f[0].abs().max(f[1].abs());
            for c in 0..2 {
                let lap = (u(x + h, y)[c] + u(x - h, y)[c] + u(x, y + h)[c] + u(x, y - h)[c]
                    - 4.0 * u(x, y)[c])
                    / (h * h);
                assert!(
                    (f[c] - MU * lap).abs() < 1e-4 * scale,
                    "{c}: {} vs {}",
                    f[c],
                    MU * lap
                );
            }
        }
    }
}
