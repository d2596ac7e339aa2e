//! Shared helpers of the coupling and run tests (included with `#[path]`; as a test target of
//! its own it has no tests).
#![allow(dead_code)]

use capsule_case::case::{Coupling, CouplingScheme};
use capsule_coupling::fluid::fake::{FakeFluid, FakeFluidParams};
use capsule_coupling::Structure;
use capsule_membrane::{Membrane, MembraneParams};
use nalgebra::{DMatrix, DVector, Vector2};

/// Seed capsule (docs/PHYSICS.md §2): a = 0.3505 mm, α = 0.1, K = 6.65e-5 N/m, h = 1e-5 m, centred at
/// x = 0.75 mm, with `points` nodes on the half membrane.
pub fn seed_membrane(points: usize) -> (Membrane, Vec<Vector2<f64>>) {
    let h = 1.0e-5;
    let params = MembraneParams::new(6.65e-5 / h, h).unwrap();
    Membrane::pre_inflated_half_circle(0.75e-3, 0.3505e-3, 0.1, points, params)
}

pub fn settings(scheme: CouplingScheme) -> Coupling {
    Coupling {
        scheme,
        tolerance: 1e-6,
        max_iterations: 400,
        relaxation: 0.5,
        reuse: 0,
        filter: 1e-10,
        max_retries: 0,
        sampling: capsule_case::case::Sampling::Basis,
        stream_spline: capsule_case::case::StreamSpline::Interpolating,
        spreading: capsule_case::case::Spreading::Adjoint,
        kink_correction: capsule_case::case::KinkCorrection::None,
        predictor: capsule_case::case::Predictor::ConstantVelocity,
    }
}

/// A fake fluid translating at `v0` along x with mobility `c`, no start-up.
pub fn fake(v0: f64, mobility: f64) -> FakeFluid {
    FakeFluid::new(FakeFluidParams {
        translation: Vector2::new(v0, 0.0),
        mobility,
        single_phase_pressure: 0.25,
        pressure_per_force: 1.0e4,
        startup: None,
    })
}

pub fn flat(x: &[Vector2<f64>]) -> DVector<f64> {
    DVector::from_iterator(2 * x.len(), x.iter().flat_map(|p| [p.x, p.y]))
}

pub fn unflat(v: &DVector<f64>) -> Vec<Vector2<f64>> {
    v.as_slice()
        .chunks_exact(2)
        .map(|c| Vector2::new(c[0], c[1]))
        .collect()
}

/// Central finite-difference Jacobian of the membrane forces `∂F/∂X` at `x` (2N × 2N).
pub fn force_jacobian(m: &Membrane, x: &[Vector2<f64>]) -> DMatrix<f64> {
    let x0 = flat(x);
    let n = x0.len();
    let eps = 1e-6 * m.rest_lengths[0];
    let mut j = DMatrix::zeros(n, n);
    for k in 0..n {
        let (mut xp, mut xm) = (x0.clone(), x0.clone());
        xp[k] += eps;
        xm[k] -= eps;
        let fp = flat(&m.nodal_forces(&unflat(&xp)));
        let fm = flat(&m.nodal_forces(&unflat(&xm)));
        j.set_column(k, &((fp - fm) / (2.0 * eps)));
    }
    j
}

/// Stiffness of the coupling map `H(X) = Xⁿ + dt(U₀ + c F(X))`: the spectral radius of its
/// Jacobian `dt·c·∂F/∂X` (symmetrised: the forces are an energy gradient).
pub fn coupling_stiffness(m: &Membrane, x: &[Vector2<f64>], dt: f64, mobility: f64) -> f64 {
    let j = force_jacobian(m, x);
    let sym = (&j + j.transpose()) * 0.5;
    let eig = sym.symmetric_eigenvalues();
    dt * mobility * eig.iter().fold(0.0f64, |a, e| a.max(e.abs()))
}

/// Mobility that gives the coupling map the stiffness `s` at `x` for step `dt`.
pub fn mobility_for_stiffness(m: &Membrane, x: &[Vector2<f64>], dt: f64, s: f64) -> f64 {
    s / coupling_stiffness(m, x, dt, 1.0)
}

/// Independent reference of one backward-Euler step with the fake fluid: Newton on
/// `G(X) = X − advect(Xⁿ, U₀ + c F(X), dt)` with a finite-difference Jacobian, to 1e-13.
pub fn newton_step(
    m: &Membrane,
    x_n: &[Vector2<f64>],
    dt: f64,
    v0: f64,
    mobility: f64,
) -> Vec<Vector2<f64>> {
    let g = |x: &[Vector2<f64>]| {
        let u: Vec<Vector2<f64>> = m
            .nodal_forces(x)
            .iter()
            .map(|f| Vector2::new(v0, 0.0) + f * mobility)
            .collect();
        flat(x) - flat(&Structure::advect(m, x_n, &u, dt))
    };
    let mut x = flat(x_n);
    let scale = x.norm();
    for _ in 0..30 {
        let xs = unflat(&x);
        let r = g(&xs);
        if r.norm() < 1e-15 * scale {
            break;
        }
        let n = x.len();
        let eps = 1e-7 * m.rest_lengths[0];
        let mut jac = DMatrix::zeros(n, n);
        for k in 0..n {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += eps;
            xm[k] -= eps;
            jac.set_column(k, &((g(&unflat(&xp)) - g(&unflat(&xm))) / (2.0 * eps)));
        }
        x -= jac.lu().solve(&r).expect("Newton Jacobian is regular");
    }
    unflat(&x)
}

pub fn max_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// A seed-like case (docs/PHYSICS.md §2 values) with a small capsule of `points` nodes, run for
/// `steps` steps of `dt`, writing into `dir`.
pub fn seed_case(
    points: usize,
    dt: f64,
    steps: usize,
    dir: &std::path::Path,
) -> capsule_case::case::Case {
    use capsule_case::case::*;
    let (mu, rho, hs) = (1.0e-3, 1000.0, 0.5e-3);
    let mean_velocity = 1.0e-3;
    let (nu, h, alpha, ca) = (0.499, 1.0e-5, 0.1, 0.06);
    let g_s = mu * mean_velocity / ca;
    let e = 2.0 * (1.0 + nu) * g_s / h;
    let radius = 1.63 * 0.215e-3;
    Case {
        name: "test".into(),
        source: dir.join("test.toml"),
        channel: capsule_case::Channel::cosine(hs, 0.215e-3, 4.5e-3, 1),
        mesh: MeshSpec { nx: 243, ny: 27 },
        fluid: Fluid {
            density: rho,
            viscosity: mu,
            discretisation: Discretisation::Q2P1disc,
            viscous_form: ViscousForm::Gradient,
            inertia: Inertia::Unsteady,
            time_scheme: TimeScheme::Bdf1,
        },
        flow: Flow {
            reynolds: rho * mean_velocity * 2.0 * hs / mu,
            mean_velocity,
            initial: InitialFlow::Rest,
        },
        capsules: vec![Capsule {
            radius_ratio: 1.63,
            radius,
            unstressed_radius: radius / (1.0 + alpha),
            capillary_number: ca,
            shear_modulus: g_s,
            youngs_modulus: e,
            poisson_ratio: nu,
            thickness: h,
            pre_inflation: alpha,
            pre_stress: alpha * e / (1.0 - nu * nu),
            line_stiffness: e * h / (1.0 - nu * nu),
            points,
            centre_x: 0.75e-3,
            centre_y: 0.0,
            area_correction: false,
            law: capsule_case::case::MembraneLaw::Hookean,
            skalak_c: 1.0,
            bending_modulus: 0.0,
        }],
        // The defaults of `[contact]`: the smallest cell, K/range.
        contact: Some(Contact {
            model: ContactModel::Harmonic,
            range: (4.5e-3 / 243.0_f64).min(0.215e-3 / 27.0),
            strength: e * h / (1.0 - nu * nu) / (4.5e-3 / 243.0_f64).min(0.215e-3 / 27.0),
        }),
        time: Time {
            dt,
            end: dt * steps as f64,
        },
        coupling: Coupling {
            scheme: CouplingScheme::IqnIls,
            tolerance: 1e-6,
            max_iterations: 50,
            relaxation: 0.5,
            reuse: 8,
            filter: 1e-10,
            max_retries: 4,
            sampling: Sampling::Basis,
            stream_spline: capsule_case::case::StreamSpline::Interpolating,
            spreading: Spreading::Adjoint,
            kink_correction: capsule_case::case::KinkCorrection::None,
            predictor: Predictor::ConstantVelocity,
        },
        output: Output {
            dir: dir.to_path_buf(),
            fields_every: 0,
            fields_at: vec![],
            snapshots_every: 0,
            checkpoint_every: 0,
        },
    }
}

/// A fresh empty directory under the target's temporary directory.
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("capsule-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
