//! Time stepping (BDF1, BDF2, inertia none/unsteady/full): temporal convergence orders,
//! the steady limit, explicit convection against Newton, trial/rewind/commit and
//! checkpoints.

mod common;

use capsule_case::case::{Inertia, TimeScheme, ViscousForm};
use capsule_fluid::{ChannelFlow, Checkpoint, PressureSpace};
use common::*;

const POINT: [[f64; 2]; 1] = [[1.0e-3, 0.2e-3]];
const FORCE: [[f64; 2]; 1] = [[2.0e-6, 1.0e-6]];

fn straight(scheme: TimeScheme, inertia: Inertia) -> ChannelFlow {
    let ch = straight_channel(0.5e-3, 2.0e-3);
    let mut s = settings(PressureSpace::P1Disc, ViscousForm::Gradient, inertia);
    s.time_scheme = scheme;
    ChannelFlow::new(&mesh(&ch, 8, 4), s).unwrap()
}

/// From the steady single-phase flow, a constant point force switched on at t = 0 (smooth
/// semi-discrete solution); the velocity vector at t = T.
fn run(scheme: TimeScheme, steps: usize, t_end: f64) -> Vec<f64> {
    let mut f = straight(scheme, Inertia::Unsteady);
    f.set_initial_steady().unwrap();
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        f.trial_step(dt, &POINT, &FORCE).unwrap();
        f.commit().unwrap();
    }
    let nvel = 2 * f.dofs().velocity_nodes;
    f.state().u[..nvel].to_vec()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn bdf1_is_first_order_and_bdf2_second_order_in_time() {
    let t_end = 0.05;
    let reference = run(TimeScheme::Bdf2, 1024, t_end);
    for (scheme, min_rate) in [(TimeScheme::Bdf1, 0.9), (TimeScheme::Bdf2, 1.85)] {
        let errors: Vec<f64> = [8, 16, 32, 64]
            .iter()
            .map(|&n| distance(&run(scheme, n, t_end), &reference))
            .collect();
        let r = rates(&errors);
        eprintln!("{scheme:?}: errors {errors:?}, rates {r:.3?}");
        assert!(r.iter().all(|&x| x > min_rate), "{scheme:?} rates {r:?}");
    }
}

#[test]
fn long_steps_reach_the_steady_stokes_solution() {
    let mut f = straight(TimeScheme::Bdf2, Inertia::Unsteady);
    f.set_initial_rest();
    for _ in 0..30 {
        f.trial_step(10.0, &POINT, &FORCE).unwrap();
        f.commit().unwrap();
    }
    let steady = f.solve_steady(&POINT, &FORCE).unwrap();
    let d = distance(&f.state().u, &steady) / distance(&steady, &vec![0.0; steady.len()]);
    assert!(d < 1e-9, "relative distance to steady Stokes {d:e}");
    assert!((f.state().time - 300.0).abs() < 1e-9);
}

#[test]
fn explicit_convection_converges_to_the_newton_navier_stokes_solution() {
    let m = mesh(&seed_channel(), 48, 6);
    let s = settings(PressureSpace::Q1, ViscousForm::Gradient, Inertia::Full);
    let mut f = ChannelFlow::new(&m, s).unwrap();
    let newton = f.steady_single_phase().unwrap();
    let mut stokes = ChannelFlow::new(
        &m,
        settings(PressureSpace::Q1, ViscousForm::Gradient, Inertia::None),
    )
    .unwrap();
    let p_stokes = stokes.steady_single_phase().unwrap();
    f.set_initial_rest();
    let mut p = 0.0;
    for _ in 0..60 {
        p = f.trial_step(0.05, &[], &[]).unwrap().inlet_pressure;
        f.commit().unwrap();
    }
    eprintln!("Newton {newton:.9}, explicit-convection limit {p:.9}, Stokes {p_stokes:.9}");
    assert!((p / newton - 1.0).abs() < 1e-9, "{p} vs {newton}");
    // Convection matters at this level: the Stokes value differs by more than the tolerance.
    assert!((p_stokes / newton - 1.0).abs() > 1e-6);
}

#[test]
fn inertia_none_steps_are_steady_stokes_with_the_forces() {
    let mut f = straight(TimeScheme::Bdf1, Inertia::None);
    f.set_initial_rest();
    let out = f.trial_step(1e-3, &POINT, &FORCE).unwrap();
    let steady = f.solve_steady(&POINT, &FORCE).unwrap();
    assert!((out.inlet_pressure / f.inlet_pressure_of(&steady) - 1.0).abs() < 1e-12);
}

#[test]
fn trials_rewind_commit_and_checkpoints_are_exact() {
    let mut f = straight(TimeScheme::Bdf2, Inertia::Full);
    f.set_initial_rest();
    for _ in 0..3 {
        f.trial_step(1e-3, &POINT, &FORCE).unwrap();
        f.commit().unwrap();
    }
    let cp = f.checkpoint();
    // JSON round trip (serde_json with `float_roundtrip`: bit-exact f64).
    let text = serde_json::to_string(&cp).unwrap();
    let a = f.trial_step(1e-3, &POINT, &FORCE).unwrap();
    // A trial with other forces, then a rewind: the committed state is untouched.
    f.trial_step(5e-4, &POINT, &[[1.0, 1.0]]).unwrap();
    f.rewind();
    assert!(f.commit().is_err(), "commit after rewind has no trial");
    let b = f.trial_step(1e-3, &POINT, &FORCE).unwrap();
    assert_eq!(a, b);
    f.commit().unwrap();
    let after = f.state().clone();
    // Restore into a fresh solver and repeat the step.
    let mut g = straight(TimeScheme::Bdf2, Inertia::Full);
    let cp2: Checkpoint = serde_json::from_str(&text).unwrap();
    g.restore(&cp2).unwrap();
    let c = g.trial_step(1e-3, &POINT, &FORCE).unwrap();
    g.commit().unwrap();
    assert_eq!(a, c);
    assert_eq!(g.state(), &after);
    // A checkpoint of another mesh is refused.
    let mut h = ChannelFlow::new(
        &mesh(&straight_channel(0.5e-3, 2.0e-3), 4, 2),
        settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::Full),
    )
    .unwrap();
    assert!(h.restore(&cp2).is_err());
}

#[test]
fn start_up_spike_scales_like_one_over_dt() {
    // DESIGN §3: from rest with the inlet imposed at t = 0 the first inlet pressure is an
    // impulse ~ 1/dt.
    let mut p = Vec::new();
    for dt in [1e-3, 5e-4] {
        let mut f = straight(TimeScheme::Bdf1, Inertia::Unsteady);
        f.set_initial_rest();
        p.push(f.trial_step(dt, &[], &[]).unwrap().inlet_pressure);
    }
    let ratio = p[1] / p[0];
    assert!((ratio - 2.0).abs() < 0.1, "spike ratio {ratio} ({p:?})");
}
