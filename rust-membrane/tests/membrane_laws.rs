//! The membrane laws (Hookean, neo-Hookean, Skalak) and the bending energy: each law's
//! inflation of a pre-inflated circle against its closed form, forces = −∇energy, the force
//! Jacobian against differences, zero net force and torque, the Hookean small-strain limit,
//! and the discrete bending energy of a circle converging to πκ/R at second order.

mod membrane_common;

use capsule_case::case::MembraneLaw;
use capsule_membrane::{
    max_curvature, FullRing, Hookean, Law, Membrane, MembraneParams, NeoHookean, Skalak, TensionLaw,
};
use membrane_common::{
    cross, energy_gradient, force_differences, max_norm, paper_capsule, paper_params,
    perturbed_half, random_ring, Rng,
};
use nalgebra::Vector2;
use std::f64::consts::PI;

/// The paper's shear modulus as a stress, `G = G_s/h`, Pa.
fn g() -> f64 {
    let c = paper_capsule();
    c.shear_modulus / c.thickness
}

/// A bending modulus that matters on the paper's capsule: `κ/(G_s a²)` = 0.05.
fn kappa() -> f64 {
    let c = paper_capsule();
    0.05 * c.shear_modulus * c.radius * c.radius
}

/// The three laws with the paper's constants (Skalak at C = 1 and at C = 0.3).
fn laws() -> Vec<Law> {
    vec![
        paper_params().law,
        Law::NeoHookean(NeoHookean { shear_modulus: g() }),
        Law::Skalak(Skalak {
            shear_modulus: g(),
            c: 1.0,
        }),
        Law::Skalak(Skalak {
            shear_modulus: g(),
            c: 0.3,
        }),
    ]
}

fn params(law: Law, kappa: f64) -> MembraneParams {
    paper_params()
        .with_law(law)
        .unwrap()
        .with_bending(kappa)
        .unwrap()
}

/// The closed form of each law, written apart from the implementation.
fn closed_form_tension(law: &Law, lambda: f64) -> f64 {
    match *law {
        Law::Hookean(Hookean { modulus }) => modulus * (lambda - 1.0),
        Law::NeoHookean(NeoHookean { shear_modulus }) => {
            shear_modulus * (lambda - 1.0 / (lambda * lambda * lambda))
        }
        Law::Skalak(Skalak { shear_modulus, c }) => {
            shear_modulus * lambda * ((lambda * lambda - 1.0) + c * (lambda * lambda - 1.0))
        }
    }
}

fn half_with(p: MembraneParams, points: usize, seed: u64) -> (Membrane, Vec<Vector2<f64>>) {
    let (m, x) = perturbed_half(points, 0.25, seed);
    (Membrane::new(m.rest_lengths, p).unwrap(), x)
}

// ------------------------------------------------------------ the laws: closed forms

#[test]
fn pre_inflated_circle_carries_each_laws_inflation_law() {
    // On the regular N-gon of radius a with ℓ0 = ℓ/(1+α), every segment's stretch is 1+α
    // and the load per unit length of a node, |F_k|/ℓ, is exactly h T(1+α)/a: the
    // inflation (Laplace) law p(a) = h T(a/a0)/a of the law.
    let h = paper_params().thickness;
    let a = paper_capsule().radius;
    for law in laws() {
        for alpha in [0.02, 0.1, 0.4] {
            let (ring, x) =
                FullRing::pre_stressed_circle(Vector2::zeros(), a, alpha, 64, params(law, 0.0))
                    .unwrap();
            let t = closed_form_tension(&law, 1.0 + alpha);
            for tj in ring.tensions(&x) {
                assert!(
                    (tj - t).abs() <= 1e-10 * t,
                    "{law:?} α = {alpha}: {tj} vs {t}"
                );
            }
            let l = (x[1] - x[0]).norm();
            let p = h * t / a;
            for (k, f) in ring.nodal_forces(&x).iter().enumerate() {
                let inward = -x[k].normalize().dot(f);
                assert!(
                    (f.norm() / l - p).abs() <= 1e-10 * p
                        && (inward - f.norm()).abs() <= 1e-10 * f.norm(),
                    "{law:?} α = {alpha}, node {k}: {} vs {p}",
                    f.norm() / l
                );
            }
        }
    }
}

#[test]
fn the_case_and_the_membrane_agree_on_each_laws_pre_stress() {
    // capsule.pre_stress (rust-case, what `capsule check` prints) is the membrane's T(1+α)
    // on the initial half circle, for every law.
    for (law, c) in [
        (MembraneLaw::Hookean, 1.0),
        (MembraneLaw::NeoHookean, 1.0),
        (MembraneLaw::Skalak, 1.0),
        (MembraneLaw::Skalak, -0.2),
    ] {
        let mut capsule = paper_capsule();
        capsule.law = law;
        capsule.skalak_c = c;
        let g = capsule.shear_modulus / capsule.thickness;
        let s = capsule.youngs_modulus / (1.0 - capsule.poisson_ratio.powi(2));
        capsule.pre_stress = law.tension(1.0 + capsule.pre_inflation, g, s, c);
        let (m, x) = Membrane::from_capsule(&capsule);
        assert_eq!(m.params.law.name(), law.name());
        let t0 = capsule.pre_stress;
        assert!((m.params.law_pre_stress(capsule.pre_inflation) - t0).abs() <= 1e-12 * t0);
        for t in m.tensions(&x) {
            assert!((t - t0).abs() <= 1e-10 * t0, "{law:?}: {t} vs {t0}");
        }
        let slope = m.params.law.tension_slope(1.0 + capsule.pre_inflation);
        let expected = law.tension_slope(1.0 + capsule.pre_inflation, g, s, c);
        assert!((slope - expected).abs() <= 1e-12 * expected);
    }
}

#[test]
fn energy_density_integrates_to_the_tension() {
    // W(1) = 0, W' = T (central differences), T' = slope.
    for law in laws() {
        assert_eq!(law.energy_density(1.0), 0.0);
        assert_eq!(law.tension(1.0), 0.0);
        for lambda in [0.7, 0.95, 1.0, 1.1, 1.6] {
            let e = 1e-6;
            let dw = (law.energy_density(lambda + e) - law.energy_density(lambda - e)) / (2.0 * e);
            let dt = (law.tension(lambda + e) - law.tension(lambda - e)) / (2.0 * e);
            let scale = law.small_strain_modulus();
            assert!(
                (dw - law.tension(lambda)).abs() <= 1e-8 * scale,
                "{law:?} at {lambda}"
            );
            assert!(
                (dt - law.tension_slope(lambda)).abs() <= 1e-8 * scale,
                "{law:?} at {lambda}"
            );
        }
    }
}

#[test]
fn small_strain_limit_is_the_hookean_law_of_the_same_shear_modulus() {
    // Each law linearises to Hooke's plane-strain T = E/(1−ν²) ε with E = 2(1+ν_s)G and the
    // law's surface Poisson ratio: ν_s = 1/2 for neo-Hooke, C/(1+C) for Skalak. The
    // difference is O(ε²): its relative size falls like 1.5ε, measured.
    let g = g();
    let hookean_modulus = |nu: f64| 2.0 * (1.0 + nu) * g / (1.0 - nu * nu);
    let cases: Vec<(Law, f64)> = vec![
        (Law::NeoHookean(NeoHookean { shear_modulus: g }), 0.5),
        (
            Law::Skalak(Skalak {
                shear_modulus: g,
                c: 1.0,
            }),
            0.5,
        ),
        (
            Law::Skalak(Skalak {
                shear_modulus: g,
                c: 0.3,
            }),
            0.3 / 1.3,
        ),
        (
            Law::Skalak(Skalak {
                shear_modulus: g,
                c: -0.4,
            }),
            -0.4 / 0.6,
        ),
    ];
    for (law, nu) in cases {
        let s = hookean_modulus(nu);
        let hooke = Hookean { modulus: s };
        assert!(
            (law.small_strain_modulus() - s).abs() <= 1e-14 * s,
            "{law:?}: {} vs {s}",
            law.small_strain_modulus()
        );
        for eps in [1e-3, 1e-4, 1e-5] {
            for sign in [1.0, -1.0] {
                let lambda = 1.0 + sign * eps;
                let rel = (law.tension(lambda) - hooke.tension(lambda)).abs()
                    / hooke.tension(lambda).abs();
                // 1.5ε for both laws (T = S(ε − 1.5ε² + …)); a tolerance at 2ε, above ε.
                assert!(
                    rel <= 2.0 * eps && rel >= 1.0 * eps,
                    "{law:?} ε = {eps}: {rel:e}"
                );
                let erel = (law.energy_density(lambda) - hooke.energy_density(lambda)).abs()
                    / hooke.energy_density(lambda);
                assert!(erel <= 2.0 * eps, "{law:?} ε = {eps}: energy {erel:e}");
            }
        }
    }
    // With the case's ν = 0.499 and the same G_s, the paper's Hookean modulus is 0.2 % below
    // neo-Hooke's 4G: the three laws coincide at small strain to that.
    let paper = paper_params().stiffness;
    let rel = (4.0 * g - paper) / paper;
    assert!(rel > 0.0 && rel < 2.5e-3, "{rel:e}");
}

#[test]
fn hookean_law_is_the_papers_kernel_bit_for_bit() {
    // The default params and the trait's Hookean give the kernel's forces and tensions of
    // the original expression T = S(ℓ/ℓ0 − 1), compared with ==.
    let (m, x) = perturbed_half(24, 0.3, 5);
    let p = paper_params();
    assert_eq!(
        p.law,
        Law::Hookean(Hookean {
            modulus: p.stiffness
        })
    );
    assert_eq!(p.bending_modulus, 0.0);
    for (j, t) in m.tensions(&x).iter().enumerate() {
        let l = (x[j + 1] - x[j]).norm();
        assert_eq!(*t, p.stiffness * (l / m.rest_lengths[j] - 1.0));
    }
    let f = m.nodal_forces(&x);
    let mut expected = vec![Vector2::zeros(); x.len()];
    for j in 0..x.len() - 1 {
        let d = x[j + 1] - x[j];
        let l = d.norm();
        let pull = d * (p.thickness * (p.stiffness * (l / m.rest_lengths[j] - 1.0)) / l);
        expected[j] += pull;
        expected[j + 1] -= pull;
    }
    let last = x.len() - 1;
    expected[0].y = 0.0;
    expected[last].y = 0.0;
    assert_eq!(f, expected);
}

// ------------------------------------------------------------ energy, forces, Jacobian

#[test]
fn every_laws_forces_are_minus_the_energy_gradient() {
    for law in laws() {
        for kappa in [0.0, kappa()] {
            let (m, x) = half_with(params(law, kappa), 20, 11);
            let f = m.nodal_forces(&x);
            let eps = 1e-6 * m.rest_lengths[0];
            let g = energy_gradient(|y| m.energy(y), &x, eps);
            let scale = max_norm(&f);
            let last = x.len() - 1;
            let worst = (0..x.len())
                .map(|k| {
                    let mut gk = -g[k];
                    if k == 0 || k == last {
                        gk.y = 0.0;
                    }
                    (f[k] - gk).norm() / scale
                })
                .fold(0.0, f64::max);
            eprintln!(
                "{} κ = {kappa:e}: forces vs −∇energy {worst:.1e}",
                law.name()
            );
            for k in 0..x.len() {
                let mut gk = -g[k];
                if k == 0 || k == last {
                    gk.y = 0.0; // the end nodes' y is constrained (Eq. 15)
                }
                assert!(
                    (f[k] - gk).norm() <= 1e-6 * scale,
                    "{law:?} κ = {kappa:e}, node {k}: {:e}",
                    (f[k] - gk).norm() / scale
                );
            }
            let (ring, xr) = random_ring(15, 3, params(law, kappa));
            let f = ring.nodal_forces(&xr);
            let g = energy_gradient(|y| ring.energy(y), &xr, 1e-6 * ring.rest_lengths[0]);
            let scale = max_norm(&f);
            for k in 0..xr.len() {
                assert!(
                    (f[k] + g[k]).norm() <= 1e-6 * scale,
                    "{law:?} κ = {kappa:e} ring node {k}: {:e}",
                    (f[k] + g[k]).norm() / scale
                );
            }
        }
    }
}

#[test]
fn every_laws_force_jacobian_matches_differences_and_is_symmetric() {
    for law in laws() {
        for kappa in [0.0, kappa()] {
            let (m, x) = half_with(params(law, kappa), 14, 23);
            let jac = m.force_jacobian(&x);
            let mut fd = force_differences(|y| m.nodal_forces(y), &x, 1e-5 * m.rest_lengths[0]);
            let n = m.points();
            fd.column_mut(1).fill(0.0);
            fd.column_mut(2 * n - 1).fill(0.0);
            let scale = jac.amax();
            let err = (&jac - &fd).amax() / scale;
            eprintln!(
                "{} κ = {kappa:e}: half-membrane Jacobian vs differences {err:.1e}",
                law.name()
            );
            assert!(err <= 1e-6, "{law:?} κ = {kappa:e}: {err:e}");
            assert!((&jac - jac.transpose()).amax() <= 1e-12 * scale);

            let (ring, xr) = random_ring(13, 29, params(law, kappa));
            let jac = ring.force_jacobian(&xr);
            let fd = force_differences(|y| ring.nodal_forces(y), &xr, 1e-5 * ring.rest_lengths[0]);
            let scale = jac.amax();
            let err = (&jac - &fd).amax() / scale;
            assert!(err <= 1e-6, "{law:?} κ = {kappa:e} ring: {err:e}");
            assert!((&jac - jac.transpose()).amax() <= 1e-12 * scale);
        }
    }
}

#[test]
fn every_law_has_zero_net_force_and_torque_on_the_ring() {
    for law in laws() {
        for kappa in [0.0, kappa()] {
            for seed in 0..5 {
                let (ring, x) = random_ring(31, 100 + seed, params(law, kappa));
                let f = ring.nodal_forces(&x);
                let scale = max_norm(&f);
                let r = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
                let sum: Vector2<f64> = f.iter().sum();
                let torque: f64 = x.iter().zip(&f).map(|(p, f)| cross(*p, *f)).sum();
                assert!(sum.norm() <= 1e-12 * scale * 31.0, "{law:?}: {sum:?}");
                assert!(
                    torque.abs() <= 1e-12 * scale * r * 31.0,
                    "{law:?}: {torque:e}"
                );
            }
        }
    }
}

#[test]
fn half_membrane_is_half_the_mirrored_ring_for_every_law_with_bending() {
    for law in laws() {
        let (m, x) = half_with(params(law, kappa()), 18, 41);
        let (ring, xr) = FullRing::mirror(&m, &x);
        assert_eq!(ring.params, m.params);
        let (wh, wr) = (m.energy(&x), ring.energy(&xr));
        assert!(
            (2.0 * wh - wr).abs() <= 1e-12 * wr,
            "{law:?}: {wh:e} vs {wr:e}"
        );
        let (bh, br) = (m.bending_energy(&x), ring.bending_energy(&xr));
        assert!((2.0 * bh - br).abs() <= 1e-12 * br && bh > 0.0);
        let (fh, fr) = (m.nodal_forces(&x), ring.nodal_forces(&xr));
        let scale = max_norm(&fr);
        let last = x.len() - 1;
        for k in 1..last {
            assert!((fh[k] - fr[k]).norm() <= 1e-12 * scale, "{law:?} node {k}");
        }
        for k in [0, last] {
            assert!((fh[k].x - 0.5 * fr[k].x).abs() <= 1e-12 * scale);
            assert_eq!(fh[k].y, 0.0);
        }
        let (ch, cr) = (m.curvatures(&x), ring.curvatures(&xr));
        for k in 0..=last {
            assert!((ch[k] - cr[k]).abs() <= 1e-12 * cr[k].abs().max(1.0));
        }
    }
}

// ------------------------------------------------------------ bending

#[test]
fn circle_bending_energy_converges_to_pi_kappa_over_r_at_second_order() {
    // (κ/2)∮c² ds = πκ/R on the circle; the regular N-gon holds (πκ/R)(π/N)/sin(π/N).
    let r = paper_capsule().radius;
    let kappa = kappa();
    let exact = PI * kappa / r;
    let p = params(paper_params().law, kappa);
    let mut errors = Vec::new();
    for n in [16usize, 32, 64, 128, 256] {
        let (ring, x) = FullRing::pre_stressed_circle(Vector2::zeros(), r, 0.1, n, p).unwrap();
        let e = ring.bending_energy(&x);
        let closed = exact * (PI / n as f64) / (PI / n as f64).sin();
        assert!(
            (e - closed).abs() <= 1e-12 * exact,
            "N = {n}: {e} vs {closed}"
        );
        // the half ring with the same spacing holds half of it
        let (m, xh) = Membrane::pre_inflated_half_circle(0.0, r, 0.1, n / 2 + 1, p);
        let eh = m.bending_energy(&xh);
        assert!(
            (2.0 * eh - e).abs() <= 1e-12 * e,
            "half ring N = {n}: {eh} vs {e}/2"
        );
        // every node's curvature is 1/R to O(1/N²)
        let c = max_curvature(&xh);
        assert!((c * r - 1.0).abs() <= 2.0 * (PI / n as f64).powi(2) / 6.0 + 1e-12);
        errors.push((n, (e - exact).abs() / exact));
    }
    let rates: Vec<f64> = errors
        .windows(2)
        .map(|w| (w[0].1 / w[1].1).log2())
        .collect();
    eprintln!("bending energy of the N-gon: relative errors {errors:?}, rates {rates:?}");
    for rate in &rates {
        assert!(*rate >= 1.8 && *rate <= 2.2, "{rates:?}");
    }
    // and the leading term is π²/(6N²)
    let (n, e) = errors[errors.len() - 1];
    let lead = PI * PI / (6.0 * (n * n) as f64);
    assert!((e - lead).abs() <= 0.01 * lead, "{e:e} vs {lead:e}");
}

#[test]
fn bending_energy_scales_as_one_over_size_and_pushes_a_circle_outwards() {
    // E_b is homogeneous of degree −1 in the positions, so Σ X·F_b = E_b for any shape
    // (Euler; ΣF_b = 0 makes the origin irrelevant). On the circle the force is radial,
    // outward, the same at every node: E_b = πκ/R falls as R grows.
    let p = MembraneParams::new(1.0, 1.0)
        .unwrap()
        .with_bending(kappa())
        .unwrap();
    let (ring, x) = random_ring(25, 7, p);
    let fb: Vec<Vector2<f64>> = {
        // the bending part alone: the ring with the same rest lengths as the current ones
        // carries no tension.
        let rest = (0..x.len())
            .map(|j| (x[(j + 1) % x.len()] - x[j]).norm())
            .collect();
        FullRing::new(rest, ring.params).unwrap().nodal_forces(&x)
    };
    let e = ring.bending_energy(&x);
    let virial: f64 = x.iter().zip(&fb).map(|(x, f)| x.dot(f)).sum();
    assert!((virial - e).abs() <= 1e-10 * e, "{virial:e} vs {e:e}");

    let r = paper_capsule().radius;
    let (circle, xc) = FullRing::pre_stressed_circle(Vector2::zeros(), r, 0.0, 40, p).unwrap();
    let f = circle.nodal_forces(&xc); // α = 0: no tension, bending only
    let f0 = f[0].norm();
    for (k, fk) in f.iter().enumerate() {
        let out = xc[k].normalize().dot(fk);
        assert!(
            (out - f0).abs() <= 1e-10 * f0,
            "node {k}: {out:e} vs {f0:e}"
        );
    }
    let e = circle.bending_energy(&xc);
    assert!((40.0 * f0 * r - e).abs() <= 1e-10 * e);
}

#[test]
fn bad_law_parameters_are_refused() {
    let p = paper_params();
    let e = p
        .with_law(Law::Skalak(Skalak {
            shear_modulus: 1.0,
            c: -0.5,
        }))
        .unwrap_err();
    assert!(e.to_string().contains("Skalak C"), "{e}");
    assert!(p.with_bending(-1e-18).is_err());
    assert!(p.with_bending(f64::NAN).is_err());
    assert!(p
        .with_law(Law::NeoHookean(NeoHookean { shear_modulus: 0.0 }))
        .is_err());
}

#[test]
fn whole_membrane_tends_to_the_hookean_one_at_small_strain() {
    // A nearly unstressed membrane (α = 1e-5, nodes moved by 1e-6 of a segment): the
    // neo-Hookean and Skalak (C = 1) forces are those of the Hookean membrane of modulus
    // 4G (ν_s = 1/2) to O(ε) (≤ 1e-4 relative, against strains ~1e-5), and those of the
    // paper's Hookean membrane (ν = 0.499) to its 0.2 % modulus difference.
    let c = paper_capsule();
    let alpha = 1e-5;
    let hooke_half = MembraneParams::new(4.0 * g(), c.thickness).unwrap();
    let paper = paper_params();
    for law in &laws()[1..3] {
        let p = params(*law, 0.0);
        let (m, mut x) = Membrane::pre_inflated_half_circle(c.centre_x, c.radius, alpha, 40, p);
        let mut rng = Rng::new(77);
        let l = m.rest_lengths[0];
        let last = x.len() - 1;
        for (k, q) in x.iter_mut().enumerate() {
            q.x += 1e-6 * l * rng.symmetric();
            if k != 0 && k != last {
                q.y += 1e-6 * l * rng.symmetric();
            }
        }
        let f = m.nodal_forces(&x);
        let scale = max_norm(&f);
        let against = |params: MembraneParams| {
            let h = Membrane::new(m.rest_lengths.clone(), params).unwrap();
            let fh = h.nodal_forces(&x);
            f.iter()
                .zip(&fh)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max)
                / scale
        };
        let (half, nu499) = (against(hooke_half), against(paper));
        eprintln!(
            "{}: forces vs Hooke(ν=1/2) {half:.1e}, vs the paper's Hooke {nu499:.1e}",
            law.name()
        );
        assert!(half <= 1e-4, "{law:?}: {half:e}");
        assert!((1.5e-3..=2.5e-3).contains(&nu499), "{law:?}: {nu499:e}");
    }
}
