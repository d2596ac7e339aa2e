//! Point sources and sampling (Eqs. 16–18, docs/PHYSICS.md §3): adjointness of spreading and
//! interpolation, errors for points outside the domain, and the pressure jump of a
//! pre-stressed capsule at rest (Laplace's law `Δp = T0·h/a`).

mod common;

use capsule_case::case::{Inertia, Sampling, Spreading, ViscousForm};
use capsule_fluid::points::PointSet;
use capsule_fluid::{ChannelFlow, FluidError, PressureSpace};
use common::*;

/// A small deterministic generator (xorshift) for reproducible random data.
#[test]
fn spreading_is_the_adjoint_of_sampling() {
    let ch = seed_channel();
    let m = mesh(&ch, 40, 6);
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let f = ChannelFlow::new(
            &m,
            settings(pressure, ViscousForm::Gradient, Inertia::Unsteady),
        )
        .unwrap();
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let points: Vec<[f64; 2]> = (0..97)
            .map(|_| {
                let x = rng.next() * ch.length;
                [
                    x,
                    rng.next()
                        * 0.999
                        * ch.height(x).min(m.chord_height(
                            ((x * m.nx as f64 / ch.length) as usize).min(m.nx - 1),
                            x,
                        )),
                ]
            })
            .collect();
        let forces: Vec<[f64; 2]> = (0..97)
            .map(|_| [rng.next() - 0.5, rng.next() - 0.5])
            .collect();
        let u: Vec<f64> = (0..f.dofs().len()).map(|_| rng.next() - 0.5).collect();
        let set = PointSet::locate(&m, f.dofs(), &points).unwrap();
        let mut b = vec![0.0; u.len()];
        set.spread(f.dofs(), &forces, 1.0, &mut b);
        let samples = set.sample(f.dofs(), &u);
        let power: f64 = forces
            .iter()
            .zip(&samples)
            .map(|(f, s)| f[0] * s[0] + f[1] * s[1])
            .sum();
        let bu: f64 = b.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!(
            (power - bu).abs() <= 1e-12 * power.abs().max(bu.abs()),
            "Σ F·U = {power}, b·u = {bu}"
        );
        // The spread force keeps its total: Σ_i b_i (per component) = Σ_j F_j (partition of
        // unity of the Q2 basis).
        let nv = f.dofs().velocity_nodes;
        let fx: f64 = forces.iter().map(|f| f[0]).sum();
        let bx: f64 = b[..nv].iter().sum();
        assert!((fx - bx).abs() < 1e-12 * forces.len() as f64);
    }
}

#[test]
fn a_point_outside_is_an_error_naming_it() {
    let ch = seed_channel();
    let m = mesh(&ch, 24, 4);
    let mut f = ChannelFlow::new(
        &m,
        settings(
            PressureSpace::P1Disc,
            ViscousForm::Gradient,
            Inertia::Unsteady,
        ),
    )
    .unwrap();
    let x = ch.throat_x();
    let pts = [[1e-3, 1e-4], [x, 1.01 * ch.h0]];
    let err = f.trial_step(1e-3, &pts, &[[0.0; 2]; 2]).unwrap_err();
    match &err {
        FluidError::PointOutside { index, .. } => assert_eq!(*index, 1),
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("point 1 at (2.25"), "{err}");
    assert!(matches!(
        f.trial_step(1e-3, &pts[..1], &[[0.0; 2]; 2]),
        Err(FluidError::LengthMismatch(1, 2))
    ));
}

/// The forces of Eq. 18 for a uniformly pre-stressed half circle: `F_j = T0h (t_j − t_{j−1})`,
/// the end nodes on the axis carry half the ring's force, x only.
fn circle_forces(centre: f64, a: f64, t0h: f64, n: usize) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let pts: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let th = std::f64::consts::PI * k as f64 / (n - 1) as f64;
            [centre + a * th.cos(), a * th.sin()]
        })
        .collect();
    let mut pts = pts;
    pts[0][1] = 0.0;
    pts[n - 1][1] = 0.0;
    let tangent = |k: usize| {
        let (p, q) = (pts[k], pts[k + 1]);
        let l = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        [(q[0] - p[0]) / l, (q[1] - p[1]) / l]
    };
    let mut f = vec![[0.0; 2]; n];
    for k in 1..n - 1 {
        let (t1, t0) = (tangent(k), tangent(k - 1));
        f[k] = [t0h * (t1[0] - t0[0]), t0h * (t1[1] - t0[1])];
    }
    f[0] = [t0h * tangent(0)[0], 0.0];
    f[n - 1] = [-t0h * tangent(n - 2)[0], 0.0];
    (pts, f)
}

#[test]
fn capsule_at_rest_obeys_laplace_law() {
    // For each pair of transfers: the pressure jump across a uniformly pre-stressed capsule at
    // rest against T0h/a (measured 7e-6 relative on 27×243 with 238 points), and the
    // spurious currents the discrete imbalance drives.
    let ch = seed_channel();
    let m = mesh(&ch, 243, 27);
    let (a, t0h, xc) = (0.35045e-3, 6.65e-6, 0.75e-3);
    let (pts, forces) = circle_forces(xc, a, t0h, 238);
    let laplace = t0h / a;
    for (sampling, spreading, spurious) in [
        // Measured: 1.8e-5, 2.0e-6 and 5.7e-8 m/s at the points, i.e. 2.7e-3, 3.0e-4, 8.6e-6
        // of the membrane's velocity scale T0h/μ = 6.65e-3 m/s.
        (Sampling::Basis, Spreading::Adjoint, 5e-3),
        (Sampling::StreamFunction, Spreading::Basis, 5e-4),
        (Sampling::StreamFunction, Spreading::Adjoint, 2e-5),
    ] {
        let mut s = settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::None);
        s.mean_velocity = 0.0;
        s.sampling = sampling;
        s.spreading = spreading;
        let mut f = ChannelFlow::new(&m, s).unwrap();
        let u = f.solve_steady(&pts, &forces).unwrap();
        // Mean pressure over a disc of radius a/2 inside, and at a point far outside.
        let mut inside = 0.0;
        let mut count = 0.0;
        for k in 0..20 {
            for r in [0.1, 0.3, 0.5] {
                let th = std::f64::consts::PI * (k as f64 + 0.5) / 20.0;
                inside += f
                    .pressure_of(&u, xc + r * a * th.cos(), r * a * th.sin())
                    .unwrap();
                count += 1.0;
            }
        }
        inside /= count;
        let outside = f.pressure_of(&u, 3.0e-3, 0.1e-3).unwrap();
        let jump = inside - outside;
        let set = PointSet::locate(&m, f.dofs(), &pts).unwrap();
        let upts = f
            .transfer
            .sample(f.dofs(), &set, &pts, &u)
            .iter()
            .fold(0.0f64, |m, v| m.max(v[0].hypot(v[1])));
        eprintln!(
            "{sampling:?}/{spreading:?}: jump {jump:.7e} Pa (Laplace {laplace:.7e}), \
             outside {outside:.2e} Pa, max |U| at the points {upts:.2e} m/s"
        );
        assert!(
            (jump / laplace - 1.0).abs() < 2e-5,
            "{sampling:?}/{spreading:?}: jump {jump} vs Laplace {laplace}"
        );
        assert!(
            upts < spurious * t0h / 1e-3,
            "{sampling:?}/{spreading:?}: spurious currents {upts} m/s"
        );
    }
}
