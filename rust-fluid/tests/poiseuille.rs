//! Poiseuille flow in a straight channel (β = 1, H ≡ Hs): the exact solution
//! `u = 3V̄/2 (1 − (y/Hs)²)`, `v = 0`, `p = 3μV̄(L − x)/Hs²` lies in both discrete spaces, so
//! the discrete solution must reproduce it to round-off, with the gradient form (whose natural
//! outlet condition `μ∂u/∂n − p n = 0` it satisfies).

mod common;

use capsule_case::case::{Inertia, ViscousForm};
use capsule_fluid::{ChannelFlow, PressureSpace};
use common::*;

fn check(pressure: PressureSpace, inertia: Inertia) {
    let (hs, l, vbar, mu) = (0.5e-3, 2.0e-3, 1e-3, 1e-3);
    let ch = straight_channel(hs, l);
    let m = mesh(&ch, 8, 4);
    let mut f = ChannelFlow::new(&m, settings(pressure, ViscousForm::Gradient, inertia)).unwrap();
    let p_in = f.steady_single_phase().unwrap();
    let exact_p_in = 3.0 * mu * vbar * l / (hs * hs);
    assert!(
        (p_in / exact_p_in - 1.0).abs() < 1e-10,
        "{pressure:?}: inlet pressure {p_in} vs {exact_p_in}"
    );
    f.set_initial_steady().unwrap();
    let u = f.state().u.clone();
    let dofs = f.dofs().clone();
    let umax = 1.5 * vbar;
    for (n, &[_, y]) in f.positions.iter().enumerate() {
        let ue = 1.5 * vbar * (1.0 - (y / hs).powi(2));
        let ux = u[dofs.velocity_dof(n, 0)];
        let uy = u[dofs.velocity_dof(n, 1)];
        assert!(
            (ux - ue).abs() < 1e-10 * umax,
            "node {n}: u = {ux}, exact {ue}"
        );
        assert!(uy.abs() < 1e-10 * umax, "node {n}: v = {uy}");
    }
    // Pressure gradient −3μV̄/Hs², sampled inside cells.
    let g = -3.0 * mu * vbar / (hs * hs);
    for &(x, y) in &[(0.1e-3, 0.1e-3), (0.77e-3, 0.43e-3), (1.9e-3, 0.01e-3)] {
        let p = f.pressure_of(&u, x, y).unwrap();
        let pe = -g * (l - x);
        assert!(
            (p - pe).abs() < 1e-10 * exact_p_in,
            "p({x}, {y}) = {p}, exact {pe}"
        );
    }
    let gh = (f.pressure_of(&u, 1.5e-3, 0.2e-3).unwrap()
        - f.pressure_of(&u, 0.5e-3, 0.2e-3).unwrap())
        / 1.0e-3;
    assert!((gh / g - 1.0).abs() < 1e-9, "gradient {gh} vs {g}");
}

#[test]
fn poiseuille_is_exact_with_q2_p1disc() {
    check(PressureSpace::P1Disc, Inertia::None);
}

#[test]
fn poiseuille_is_exact_with_taylor_hood() {
    check(PressureSpace::Q1, Inertia::None);
}

#[test]
fn poiseuille_is_exact_with_newton_navier_stokes() {
    // u·∇u = 0 for Poiseuille flow: Newton must converge to the same exact solution.
    check(PressureSpace::P1Disc, Inertia::Full);
    check(PressureSpace::Q1, Inertia::Full);
}
