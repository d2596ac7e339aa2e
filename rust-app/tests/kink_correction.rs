//! The kink correction (`coupling.kink_correction = "local"`, capsule-coupling's `kink`
//! module) on the fixed half circle of `rust-fluid/examples/interface_order.rs` under its
//! smooth tangential load, against the kink-free reference (the kink taken out of the unknown
//! exactly, order 3–4, on ny = 36; independent of the local correction).
//!
//! - The calibrated coefficient is what the circle measures: the least-squares `c` of the
//!   tangential errors on ny = 9 and 18 within 5 % of `kink::COEFFICIENT` (a factor or a
//!   `h_n` that were wrong would move it far more).
//! - The correction, applied to the sampled velocity as the coupling applies it (the level's
//!   own nodes and nodal forces, through `KinkCorrection::velocity`), cuts the modal error of
//!   the load's mode `⟨U·τ, sin 2θ⟩` by at least 20 on both meshes (−18 % → −0.36 % on ny = 9,
//!   −8.9 % → +0.05 % on ny = 18) and the RMS tangential error by at least 3 (6.1 and 4.6); a
//!   wrong sign would double them, a factor 2 in `c` flip the modal error's sign at full size.

#[allow(dead_code)]
#[path = "../../rust-fluid/examples/interface_order.rs"]
mod example;
#[allow(dead_code)]
#[path = "../../rust-fluid/examples/near_wall_mobility.rs"]
mod near_wall;

use capsule_case::case::{MeshSpec, Sampling, Spreading, StreamSpline};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_coupling::kink::{coefficient, KinkCorrection, COEFFICIENT};
use capsule_membrane::RingKind;
use example::{load_velocity, load_velocity_on, Load, COARSE_SEGMENTS};
use nalgebra::Vector2;
use std::f64::consts::PI;
use std::ops::Range;

const RADIUS: f64 = 0.2e-3;
const X0: f64 = 0.75e-3;
/// The example's load amplitude and viscosity (N/m², Pa·s).
const AMPLITUDE: f64 = 1e-3;
const VISCOSITY: f64 = 1e-3;

/// The correction's velocity at the coarse nodes, computed on level `level`'s own nodes and
/// nodal forces (`f = A sin 2θ τ` lumped as `F_k = f(θ_k)Δs_k`, as in the example).
fn correction(spline: StreamSpline, level: usize, nx_per_ny: usize) -> Vec<Vector2<f64>> {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let ny = 9usize << level;
    let mesh = QuadMesh::channel(
        &channel,
        &MeshSpec {
            nx: nx_per_ny * ny,
            ny,
        },
    );
    let segments = COARSE_SEGMENTS << level;
    let ds = PI * RADIUS / segments as f64;
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let x: Vec<_> = (0..=segments)
        .map(|k| Vector2::new(X0 + RADIUS * theta(k).cos(), RADIUS * theta(k).sin()))
        .collect();
    let f: Vec<_> = (0..=segments)
        .map(|k| {
            let th = theta(k);
            let w = if k == 0 || k == segments {
                0.5 * ds
            } else {
                ds
            };
            Vector2::new(-th.sin(), th.cos()) * (w * AMPLITUDE * (2.0 * th).sin())
        })
        .collect();
    let kink = KinkCorrection::new(
        &mesh,
        VISCOSITY,
        spline,
        vec![(0..segments + 1, RingKind::Half)],
    );
    let du = kink.velocity(&x, &f);
    (0..=COARSE_SEGMENTS).map(|k| du[k << level]).collect()
}

struct Errors {
    /// Least-squares `c` of the uncorrected tangential errors.
    coefficient: f64,
    /// Modal error `⟨(U − U_ref)·τ, sin 2θ⟩ / ⟨U_ref·τ, sin 2θ⟩`, uncorrected and corrected.
    modal: (f64, f64),
    /// RMS tangential error over the interior nodes, uncorrected and corrected (m/s).
    rms: (f64, f64),
}

fn errors(spline: StreamSpline, level: usize, nx_per_ny: usize, reference: &[[f64; 2]]) -> Errors {
    let u = load_velocity_on(
        Sampling::StreamFunction,
        spline,
        Spreading::Adjoint,
        Load::Tangential,
        level,
        nx_per_ny,
    );
    let du = correction(spline, level, nx_per_ny);
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let ny = 9usize << level;
    let (mut eq, mut qq) = (0.0, 0.0);
    let (mut m0, mut m1, mut mref) = (0.0, 0.0, 0.0);
    let (mut r0, mut r1) = (0.0, 0.0);
    for k in 1..COARSE_SEGMENTS {
        let th = PI * k as f64 / COARSE_SEGMENTS as f64;
        let tau = |v: [f64; 2]| -th.sin() * v[0] + th.cos() * v[1];
        let e0 = tau(u[k]) - tau(reference[k]);
        let e1 = e0 + tau([du[k].x, du[k].y]);
        let (x, s) = (X0 + RADIUS * th.cos(), (2.0 * th).sin());
        let hx = 4.5e-3 / (nx_per_ny * ny) as f64;
        let hy = channel.height(x) / ny as f64;
        let q = (th.cos() * hx).hypot(th.sin() * hy) * AMPLITUDE * s / VISCOSITY;
        if s.abs() >= 0.2 {
            eq += e0 * q;
            qq += q * q;
        }
        m0 += e0 * s;
        m1 += e1 * s;
        mref += tau(reference[k]) * s;
        r0 += e0 * e0;
        r1 += e1 * e1;
    }
    let n = (COARSE_SEGMENTS - 1) as f64;
    Errors {
        coefficient: -eq / qq,
        modal: (m0 / mref, m1 / mref),
        rms: ((r0 / n).sqrt(), (r1 / n).sqrt()),
    }
}

/// The checks of the calibration tests on `levels` (0: ny = 9, 1: ny = 18) of `nx = nx_per_ny·ny` through
/// the stream function's spline `spline`: the circle's `c` within 5 % of `expected`, the modal
/// error cut by at least 20 and the RMS tangential error by at least 3. (The reference is the
/// interpolating spline's kink-free solve whatever `spline`: it is the mesh's limit.)
fn check_levels(spline: StreamSpline, levels: Range<usize>, nx_per_ny: usize, expected: f64) {
    let reference = load_velocity(
        Sampling::StreamFunction,
        Spreading::Adjoint,
        Load::TangentialCorrected,
        2,
    );
    for level in levels {
        let e = errors(spline, level, nx_per_ny, &reference);
        println!(
            "ny = {}, nx = {nx_per_ny}·ny: c = {:.4} (the code's {expected:.4}); modal error \
             {:+.3e} → {:+.3e}; RMS tangential error {:.3e} → {:.3e} m/s",
            9 << level,
            e.coefficient,
            e.modal.0,
            e.modal.1,
            e.rms.0,
            e.rms.1
        );
        assert!(
            (e.coefficient / expected - 1.0).abs() < 0.05,
            "ny = {}: the circle's c {:.4} against the code's {expected:.4}",
            9 << level,
            e.coefficient
        );
        assert!(
            e.modal.1.abs() * 20.0 < e.modal.0.abs(),
            "modal error {:+.3e} → {:+.3e}",
            e.modal.0,
            e.modal.1
        );
        assert!(
            e.rms.1 * 3.0 < e.rms.0,
            "RMS {:.3e} → {:.3e}",
            e.rms.0,
            e.rms.1
        );
    }
}

#[test]
fn the_kink_correction_removes_the_tangential_loads_first_order_error_on_a_fixed_circle() {
    check_levels(StreamSpline::Interpolating, 0..2, 9, COEFFICIENT);
}

/// On cells as flat as the throat's (`nx = 4·ny`: Δx/Δy = 2.62 at the circle's centre) the
/// circle's `c` is the table's there, 11 % above the square cells' (so a constant `c`, or a
/// table read at the wrong aspect, fails the 5 %), and the correction cuts the modal error of
/// the load's mode by at least 20 (−36.5 % → −0.93 % on ny = 9, −17.7 % → +0.18 % on ny = 18)
/// and the RMS tangential error by at least 3 (5.8 and 4.5).
#[test]
fn on_flat_cells_the_coefficient_is_the_calibrated_one_for_their_shape() {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let expected = coefficient(
        StreamSpline::Interpolating,
        (4.5e-3 / 4.0) / channel.height(X0),
    );
    assert!(expected > 1.05 * COEFFICIENT, "{expected}");
    check_levels(StreamSpline::Interpolating, 0..2, 4, expected);
}

/// The quasi-interpolating spline's `c` (`kink::QUASI_ASPECT_CALIBRATION`), nearly twice the
/// interpolating one's (which would fail by 45 %), is what the circle measures through it: on
/// square cells 0.1435 and 0.1458 on ny = 9 and 18 (the table's 0.1461), and on cells as flat
/// as the throat's 0.1468 on ny = 18 (the table's 0.1512; ny = 9, 36×9 cells, is 13 % low,
/// as in the calibration, and is not checked). The correction cuts the modal error by more
/// than 20 and the RMS tangential error by 20–24 on square cells (5.3e-6 → 2.2e-7 m/s on
/// ny = 9), against 6.1 and 4.6 for the interpolating spline: its per-node scatter is less.
#[test]
fn the_quasi_interpolating_spline_has_its_own_calibrated_coefficient() {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let square = coefficient(
        StreamSpline::QuasiInterpolating,
        0.5e-3 / channel.height(X0),
    );
    assert!(square > 1.8 * COEFFICIENT, "{square}");
    check_levels(StreamSpline::QuasiInterpolating, 0..2, 9, square);
    let flat = coefficient(
        StreamSpline::QuasiInterpolating,
        (4.5e-3 / 4.0) / channel.height(X0),
    );
    check_levels(StreamSpline::QuasiInterpolating, 1..2, 4, flat);
}

/// The calibration against a second, independent reference: the sharp solver on the same
/// mesh and nodes (`rust-fluid/examples/near_wall_mobility.rs`) measures the circle's `c` on
/// ny = 9 and 18 within 3 % of the code's (0.0800, 0.0784; the kink-free reference gave 0.0803,
/// 0.0786), and a circle whose top is 0.04 mm from the wall (0.8 and 1.6 cells) within 5 %
/// (0.0765, 0.0762): the wall's proximity does not change the tangential term. Under a normal
/// load the two agree on the load's mode to 5e-4 on both circles.
#[test]
fn the_sharp_solver_measures_the_same_coefficient_in_the_open_and_near_the_wall() {
    for (radius, tolerance) in [(0.2e-3, 0.03), (0.39e-3, 0.05)] {
        for ny in [9, 18] {
            let f = near_wall::fit(radius, ny);
            println!(
                "R = {:.2} mm, ny = {ny}: c = {:.4} (kink::COEFFICIENT {COEFFICIENT}); \
                 normal load's modal error {:+.2e}",
                radius * 1e3,
                f.all,
                f.normal
            );
            assert!(
                (f.all / COEFFICIENT - 1.0).abs() < tolerance,
                "R = {radius}, ny = {ny}: c {:.4} against {COEFFICIENT}",
                f.all
            );
            assert!(
                f.normal.abs() < 1e-3,
                "normal load's modal error {:e}",
                f.normal
            );
        }
    }
}
