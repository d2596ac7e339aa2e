//! Membrane mechanics (Eqs. 8–10, 15, 18): tension, point forces, energy consistency, the
//! symmetry-plane treatment against the full ring, invariances and the Laplace load.

mod membrane_common;

use capsule_membrane::{FullRing, Membrane, MembraneError, MembraneParams};
use membrane_common::{
    cross, energy_gradient, force_differences, max_norm, paper_capsule, paper_params,
    perturbed_half, random_ring,
};
use nalgebra::{DVector, Rotation2, Vector2};
use proptest::prelude::*;
use std::f64::consts::PI;

// ---------------------------------------------------------------- tension (Eqs. 8–10)

#[test]
fn tension_on_the_initial_shape_is_the_pre_stress_of_eq10() {
    let c = paper_capsule();
    let (m, x) = Membrane::from_capsule(&c);
    assert_eq!(m.points(), 238);
    // T0 = α E/(1−ν²): 0.1 × 6.6534 Pa (docs/PHYSICS.md §2: K = E h/(1−ν²) = 6.65e-5 N/m).
    let t0 = c.pre_inflation * c.youngs_modulus / (1.0 - c.poisson_ratio * c.poisson_ratio);
    assert!((m.params.line_stiffness() - 6.65e-5).abs() < 0.005e-5);
    assert!((m.params.pre_stress(c.pre_inflation) - t0).abs() <= 1e-15 * t0);
    for (j, t) in m.tensions(&x).iter().enumerate() {
        assert!(
            (t - t0).abs() <= 1e-12 * t0,
            "segment {j}: T = {t}, T0 = {t0}"
        );
    }
    // Eq. 9's form: T = E/(1−ν²)(s(t) − s(0))/s0 + T0 after stretching segment 5 by 3 %.
    let mut y = x.clone();
    let d = y[6] - y[5];
    y[6] = y[5] + d * 1.03;
    let s0 = m.rest_lengths[5];
    let eq9 = m.params.stiffness * (1.03 * d.norm() - d.norm()) / s0 + t0;
    let t = m.tensions(&y)[5];
    assert!((t - eq9).abs() <= 1e-12 * t0, "T = {t}, Eq. 9 = {eq9}");
}

#[test]
fn unstretched_membrane_at_rest_has_zero_forces() {
    let (m, x) = Membrane::pre_inflated_half_circle(2.0e-3, 3.0e-4, 0.0, 50, paper_params());
    assert!(m.tensions(&x).iter().all(|t| t.abs() <= 1e-12));
    assert!(max_norm(&m.nodal_forces(&x)) == 0.0);
    assert!(m.elastic_energy(&x) == 0.0);
    // The same shape pre-inflated by 10 % does pull.
    let (m, x) = Membrane::pre_inflated_half_circle(2.0e-3, 3.0e-4, 0.1, 50, paper_params());
    assert!(max_norm(&m.nodal_forces(&x)) > 0.0);
}

// ------------------------------------------------------ point forces (Eq. 18, Eq. 15)

#[test]
fn end_nodes_carry_only_the_x_component_of_their_segment_pull() {
    let (m, x) = perturbed_half(30, 0.2, 7);
    let f = m.nodal_forces(&x);
    let t = m.tensions(&x);
    let h = m.params.thickness;
    let n = m.points();
    let t0 = (x[1] - x[0]).normalize();
    let tl = (x[n - 1] - x[n - 2]).normalize();
    assert_eq!(f[0].y, 0.0);
    assert_eq!(f[n - 1].y, 0.0);
    assert!((f[0].x - h * t[0] * t0.x).abs() <= 1e-14 * f[0].x.abs());
    assert!((f[n - 1].x + h * t[n - 2] * tl.x).abs() <= 1e-14 * f[n - 1].x.abs());
    // Interior: F_j = h (T_j t_j − T_{j−1} t_{j−1}).
    for j in 1..n - 1 {
        let tj = (x[j + 1] - x[j]).normalize();
        let tp = (x[j] - x[j - 1]).normalize();
        let expected = (tj * t[j] - tp * t[j - 1]) * h;
        assert!(
            (f[j] - expected).norm() <= 1e-13 * expected.norm(),
            "node {j}"
        );
    }
}

#[test]
fn half_membrane_forces_are_minus_the_energy_gradient_with_ends_on_the_axis() {
    let (m, x) = perturbed_half(24, 0.25, 11);
    let f = m.nodal_forces(&x);
    let eps = 1e-4 * m.rest_lengths[0];
    let g = energy_gradient(|y| m.elastic_energy(y), &x, eps);
    let scale = max_norm(&f);
    let n = m.points();
    for k in 0..n {
        let mut minus_grad = -g[k];
        if k == 0 || k == n - 1 {
            // Constrained to y = 0 (Eq. 15): the y-derivative is not a force on the fluid.
            minus_grad.y = 0.0;
        }
        let err = (f[k] - minus_grad).norm() / scale;
        assert!(
            err < 1e-6,
            "node {k}: F = {:?}, −∇W = {:?}, err {err:e}",
            f[k],
            minus_grad
        );
    }
}

#[test]
fn full_ring_forces_are_minus_the_energy_gradient() {
    let (ring, x) = random_ring(20, 3, paper_params());
    let f = ring.nodal_forces(&x);
    let eps = 1e-4 * ring.rest_lengths[0];
    let g = energy_gradient(|y| ring.elastic_energy(y), &x, eps);
    let scale = max_norm(&f);
    for k in 0..x.len() {
        let err = (f[k] + g[k]).norm() / scale;
        assert!(err < 1e-6, "node {k}: err {err:e}");
    }
}

#[test]
fn full_ring_forces_have_zero_sum_and_zero_torque() {
    for (ring, x) in [
        FullRing::pre_stressed_circle(Vector2::new(1e-3, 0.0), 3.5e-4, 0.1, 64, paper_params())
            .unwrap(),
        random_ring(57, 5, paper_params()),
    ] {
        let f = ring.nodal_forces(&x);
        let scale: f64 = f.iter().map(|v| v.norm()).sum();
        let net: Vector2<f64> = f.iter().sum();
        assert!(
            net.norm() <= 1e-14 * scale,
            "net force {net:?}, scale {scale:e}"
        );
        // Torque about an arbitrary point, scaled by force × radius.
        let o = Vector2::new(0.3e-3, -0.1e-3);
        let torque: f64 = x.iter().zip(&f).map(|(p, fj)| cross(p - o, *fj)).sum();
        assert!(torque.abs() <= 1e-14 * scale * 1e-3, "torque {torque:e}");
    }
}

#[test]
fn full_ring_forces_rotate_with_the_ring_and_ignore_translation() {
    let (ring, x) = random_ring(33, 9, paper_params());
    let f = ring.nodal_forces(&x);
    let w = ring.elastic_energy(&x);
    let rot = Rotation2::new(0.7318);
    let shift = Vector2::new(-2.1e-3, 0.4e-3);
    let y: Vec<Vector2<f64>> = x.iter().map(|p| rot * p + shift).collect();
    let g = ring.nodal_forces(&y);
    let scale = max_norm(&f);
    for k in 0..x.len() {
        assert!((g[k] - rot * f[k]).norm() <= 1e-10 * scale, "node {k}");
    }
    assert!((ring.elastic_energy(&y) - w).abs() <= 1e-10 * w);
    // A rotation is not the identity on the forces: the check above is not vacuous.
    assert!((g[0] - f[0]).norm() > 0.1 * f[0].norm());
}

#[test]
fn half_forces_equal_mirrored_ring_forces_halved_on_the_axis() {
    let (m, x) = perturbed_half(40, 0.3, 21);
    let (ring, xr) = FullRing::mirror(&m, &x);
    assert_eq!(ring.points(), 2 * (m.points() - 1));
    let fh = m.nodal_forces(&x);
    let fr = ring.nodal_forces(&xr);
    let n = m.points();
    let scale = max_norm(&fr);
    for k in 0..n {
        let expected = if k == 0 || k == n - 1 {
            fr[k] * 0.5
        } else {
            fr[k]
        };
        assert!(
            (fh[k] - expected).norm() <= 1e-13 * scale,
            "node {k}: {:?} vs {:?}",
            fh[k],
            expected
        );
    }
    // The ring's axis nodes are pulled along the axis only (the mirror cancels y).
    assert!(fr[0].y.abs() <= 1e-13 * scale && fr[n - 1].y.abs() <= 1e-13 * scale);
    // Energy and tension: the half is exactly half of the mirrored whole.
    let (wh, wr) = (m.elastic_energy(&x), ring.elastic_energy(&xr));
    assert!((2.0 * wh - wr).abs() <= 1e-13 * wr);
}

// ----------------------------------------------------------------- the Laplace load

/// The pre-stressed circle puts `T0 h / a` per unit length on the fluid, towards the centre.
/// Per node over its arc `Δs_j = a Δθ` (`a Δθ/2` at the ends) the discrete load is
/// `T0 h 2 sin(Δθ/2)/(a Δθ)`: error `Δθ²/24`, second order.
#[test]
fn pre_stressed_circle_gives_the_laplace_load_at_second_order() {
    let c = paper_capsule();
    let params = paper_params();
    let t0h = params.pre_stress(c.pre_inflation) * params.thickness;
    let laplace = t0h / c.radius;
    // docs/PHYSICS.md §3: T0 h / a = 0.018985 Pa for the paper's capsule.
    assert!((laplace - 0.018985).abs() < 1e-6, "{laplace}");
    let mut errors = Vec::new();
    for points in [9, 17, 33, 65, 129, 257] {
        let (m, x) = Membrane::pre_inflated_half_circle(
            c.centre_x,
            c.radius,
            c.pre_inflation,
            points,
            params,
        );
        let f = m.nodal_forces(&x);
        let dtheta = PI / (points - 1) as f64;
        let centre = Vector2::new(c.centre_x, 0.0);
        let lengths = m.segment_lengths(&x);
        let mut err: f64 = 0.0;
        for k in 0..points {
            let end = k == 0 || k == points - 1;
            let arc = if end { 0.5 } else { 1.0 } * c.radius * dtheta;
            err = err.max(((f[k].norm() / arc) - laplace).abs() / laplace);
            // Directed to the centre.
            let inward = (centre - x[k]).normalize();
            assert!(
                f[k].dot(&inward) >= (1.0 - 1e-12) * f[k].norm(),
                "N = {points}, node {k}"
            );
            // Over the chords attributed to the node the load is exact.
            let chords = match k {
                0 => 0.5 * lengths[0],
                k if k == points - 1 => 0.5 * lengths[k - 1],
                k => 0.5 * (lengths[k - 1] + lengths[k]),
            };
            assert!((f[k].norm() / chords - laplace).abs() <= 1e-11 * laplace);
        }
        // The upper half pulls the axis down with the pressure on the diameter, 2 T0 h.
        let pull: f64 = f.iter().map(|v| v.y).sum();
        assert!((pull + 2.0 * t0h * (dtheta / 2.0).cos()).abs() <= 1e-12 * t0h);
        errors.push(err);
    }
    for w in errors.windows(2) {
        let rate = (w[0] / w[1]).log2();
        assert!((rate - 2.0).abs() < 0.05, "rate {rate}, errors {errors:?}");
    }
    assert!(errors.last().unwrap() < &1e-4);
}

// -------------------------------------------------------------------- bad input

#[test]
fn bad_membrane_input_is_an_error_naming_the_parameter() {
    let p = paper_params();
    let e = Membrane::try_pre_inflated_half_circle(0.0, 1e-4, 0.1, 2, p).unwrap_err();
    assert!(matches!(e, MembraneError::PointCount { got: 2, .. }), "{e}");
    let e = Membrane::try_pre_inflated_half_circle(0.0, -1e-4, 0.1, 20, p).unwrap_err();
    assert!(
        e.to_string().contains("radius") && e.to_string().contains("-1e-4"),
        "{e}"
    );
    let e = Membrane::try_pre_inflated_half_circle(0.0, 1e-4, -0.5, 20, p).unwrap_err();
    assert!(e.to_string().contains("pre_inflation"), "{e}");
    let e = MembraneParams::new(f64::NAN, 1e-5).unwrap_err();
    assert!(e.to_string().contains("stiffness"), "{e}");
    let e = Membrane::new(vec![1e-5, 0.0], p).unwrap_err();
    assert!(e.to_string().contains("rest length"), "{e}");
    let e = FullRing::new(vec![1e-5, 1e-5], p).unwrap_err();
    assert!(matches!(e, MembraneError::PointCount { got: 2, .. }), "{e}");
}

// ------------------------------------------------------------------------ proptest

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_closed_rings_have_zero_net_force_and_torque(points in 3usize..80, seed in any::<u64>()) {
        let (ring, x) = random_ring(points, seed, paper_params());
        let f = ring.nodal_forces(&x);
        let scale: f64 = f.iter().map(|v| v.norm()).sum();
        let net: Vector2<f64> = f.iter().sum();
        prop_assert!(net.norm() <= 1e-14 * scale);
        let torque: f64 = x.iter().zip(&f).map(|(p, fj)| cross(*p, *fj)).sum();
        let r = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
        prop_assert!(torque.abs() <= 1e-13 * scale * r);
    }

    #[test]
    fn random_half_membranes_match_their_mirrored_rings(points in 3usize..60, amplitude in 0.0f64..0.4, seed in any::<u64>()) {
        let (m, x) = perturbed_half(points, amplitude, seed);
        let (ring, xr) = FullRing::mirror(&m, &x);
        let (fh, fr) = (m.nodal_forces(&x), ring.nodal_forces(&xr));
        let scale = max_norm(&fr);
        let n = points;
        for k in 0..n {
            let expected = if k == 0 || k == n - 1 { fr[k] * 0.5 } else { fr[k] };
            prop_assert!((fh[k] - expected).norm() <= 1e-13 * scale);
        }
    }
}

// ------------------------------------------------------------ force Jacobian ∂F/∂X

#[test]
fn half_membrane_force_jacobian_matches_differences_and_is_symmetric() {
    let (m, x) = perturbed_half(16, 0.25, 31);
    let jac = m.force_jacobian(&x);
    let mut fd = force_differences(|y| m.nodal_forces(y), &x, 1e-4 * m.rest_lengths[0]);
    let n = m.points();
    // The end nodes' y are not degrees of freedom (Eq. 15).
    fd.column_mut(1).fill(0.0);
    fd.column_mut(2 * n - 1).fill(0.0);
    let scale = jac.amax();
    assert!(
        (&jac - &fd).amax() <= 1e-6 * scale,
        "{:e}",
        (&jac - &fd).amax() / scale
    );
    assert!((&jac - jac.transpose()).amax() <= 1e-12 * scale);
    assert_eq!(jac.row(1).amax(), 0.0);
    assert_eq!(jac.row(2 * n - 1).amax(), 0.0);
}

#[test]
fn ring_force_jacobian_matches_differences_and_has_the_rigid_modes() {
    let (ring, x) = random_ring(14, 17, paper_params());
    let jac = ring.force_jacobian(&x);
    let fd = force_differences(|y| ring.nodal_forces(y), &x, 1e-4 * ring.rest_lengths[0]);
    let scale = jac.amax();
    assert!((&jac - &fd).amax() <= 1e-6 * scale);
    let n = x.len();
    let f = ring.nodal_forces(&x);
    let flat =
        |v: &[Vector2<f64>]| DVector::from_iterator(2 * n, v.iter().flat_map(|p| [p.x, p.y]));
    // A translation does not change the forces; an infinitesimal rotation rotates them.
    let shift = flat(&vec![Vector2::new(0.3, -0.8); n]);
    assert!((&jac * shift).amax() <= 1e-12 * scale);
    let spin = flat(
        &x.iter()
            .map(|p| Vector2::new(-p.y, p.x))
            .collect::<Vec<_>>(),
    );
    let f_spun = flat(
        &f.iter()
            .map(|p| Vector2::new(-p.y, p.x))
            .collect::<Vec<_>>(),
    );
    let r = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
    assert!((&jac * spin - &f_spun).amax() <= 1e-10 * scale * r);
}

#[test]
fn stretched_circle_force_jacobian_is_negative_semidefinite() {
    let (ring, x) =
        FullRing::pre_stressed_circle(Vector2::zeros(), 3.5e-4, 0.1, 40, paper_params()).unwrap();
    let jac = ring.force_jacobian(&x);
    let eig = jac.symmetric_eigenvalues();
    let scale = eig.amax();
    assert!(eig.iter().all(|&l| l <= 1e-10 * scale), "{eig:?}");
    // The stiffest mode: alternating stretch of neighbouring segments, |λ| ≈ 4 K/ℓ0.
    let k = ring.params.line_stiffness();
    let l0 = ring.rest_lengths[0];
    assert!(
        (scale - 4.0 * k / l0).abs() <= 0.05 * 4.0 * k / l0,
        "{scale:e} vs {:e}",
        4.0 * k / l0
    );
}
