//! The Rust fluid in the full channel `−H(x) ≤ y ≤ H(x)` (`channel.domain = "full"`): the
//! wall on both sides, no symmetry plane, the inlet parabola over `−Hs..Hs`.
//!
//! - the single-phase steady inlet pressure equals the half channel's to 1e-10 relative
//!   (the discrete problems are mirror images: the full solution restricted to `y ≥ 0` solves
//!   the half problem), and the velocity field is mirror-symmetric to round-off;
//! - Poiseuille in a straight full channel is exact (`p_in = 3μV̄L/Hs²`, the same as the
//!   half channel's: twice the flow through twice the height);
//! - the stream-function sampling reproduces the half channel's on a symmetric field to
//!   round-off (the clamped spline of odd data has zero curvature on the axis: the natural
//!   end of the half channel), and converges at third order on an asymmetric field, as in
//!   the half channel.

mod common;

use capsule_case::case::{Inertia, Sampling, ViscousForm};
use capsule_case::channel::Domain;
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::stream::StreamFunction;
use capsule_fluid::{ChannelFlow, PressureSpace};
use common::*;

fn full(ch: &Channel) -> Channel {
    ch.clone().with_domain(Domain::Full)
}

/// The steady single-phase solution: inlet pressure, solution vector, and the solver.
fn steady(m: &QuadMesh, pressure: PressureSpace, inertia: Inertia) -> (f64, ChannelFlow) {
    let mut f = ChannelFlow::new(m, settings(pressure, ViscousForm::Gradient, inertia)).unwrap();
    let p = f.steady_single_phase().unwrap();
    f.set_initial_steady().unwrap();
    (p, f)
}

#[test]
fn the_full_channel_gives_the_half_channels_pressure_and_a_mirror_symmetric_flow() {
    let ch = seed_channel();
    let (nx, ny) = (54, 6);
    for (pressure, inertia) in [
        (PressureSpace::P1Disc, Inertia::None),
        (PressureSpace::Q1, Inertia::None),
        (PressureSpace::P1Disc, Inertia::Full),
    ] {
        let (p_half, half) = steady(&mesh(&ch, nx, ny), pressure, inertia);
        let (p_full, fullf) = steady(&mesh(&full(&ch), nx, ny), pressure, inertia);
        let rel = (p_full / p_half - 1.0).abs();
        eprintln!("{pressure:?} {inertia:?}: p_in half {p_half:.12e} Pa, full {p_full:.12e} Pa, rel {rel:.1e}");
        assert!(
            rel < 1e-10,
            "{pressure:?} {inertia:?}: {p_full} vs {p_half}"
        );
        // Mirror symmetry of the full field, and its upper half is the half channel's.
        let (dh, df) = (half.dofs().clone(), fullf.dofs().clone());
        let (uh, uf) = (&half.state().u, &fullf.state().u);
        let umax = 1.5e-3 / ch.beta();
        let (mx, my) = (2 * nx, 2 * df.ny);
        let (mut mirror, mut same): (f64, f64) = (0.0, 0.0);
        for big_j in 0..=my / 2 {
            for big_i in 0..=mx {
                let up = df.lattice_node(big_i, my / 2 + big_j);
                let down = df.lattice_node(big_i, my / 2 - big_j);
                let [yu, yd] = [fullf.positions[up][1], fullf.positions[down][1]];
                assert!(
                    (yu + yd).abs() < 1e-15 * ch.hs,
                    "lattice nodes not mirrored"
                );
                let (u_up, v_up) = (uf[df.velocity_dof(up, 0)], uf[df.velocity_dof(up, 1)]);
                let (u_dn, v_dn) = (uf[df.velocity_dof(down, 0)], uf[df.velocity_dof(down, 1)]);
                mirror = mirror.max((u_up - u_dn).abs()).max((v_up + v_dn).abs());
                let n = dh.lattice_node(big_i, big_j);
                same = same
                    .max((u_up - uh[dh.velocity_dof(n, 0)]).abs())
                    .max((v_up - uh[dh.velocity_dof(n, 1)]).abs());
            }
        }
        eprintln!(
            "  mirror defect {:.1e}, full − half {:.1e} (of {umax:.1e} m/s)",
            mirror, same
        );
        assert!(
            mirror < 1e-12 * umax,
            "{pressure:?} {inertia:?}: mirror defect {mirror:e}"
        );
        assert!(
            same < 1e-10 * umax,
            "{pressure:?} {inertia:?}: full − half {same:e}"
        );
        // Sampled at mirrored points through the basis (the located cells below the axis).
        let pts = [[0.7e-3, 0.1e-3], [2.25e-3, 0.2e-3], [3.9e-3, 0.05e-3]];
        let down: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], -p[1]]).collect();
        let (a, b) = (
            fullf.velocity_at(&pts).unwrap(),
            fullf.velocity_at(&down).unwrap(),
        );
        for (a, b) in a.iter().zip(&b) {
            assert!((a[0] - b[0]).abs() < 1e-12 * umax && (a[1] + b[1]).abs() < 1e-12 * umax);
        }
    }
}

#[test]
fn poiseuille_is_exact_in_a_straight_full_channel() {
    let (hs, l, vbar, mu) = (0.5e-3, 2.0e-3, 1e-3, 1e-3);
    let m = mesh(&full(&straight_channel(hs, l)), 8, 3);
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let (p_in, f) = steady(&m, pressure, Inertia::None);
        let exact = 3.0 * mu * vbar * l / (hs * hs);
        assert!(
            (p_in / exact - 1.0).abs() < 1e-10,
            "{pressure:?}: {p_in} vs {exact}"
        );
        let (u, dofs) = (&f.state().u, f.dofs());
        let mut below = 0;
        for (n, &[_, y]) in f.positions.iter().enumerate() {
            let ue = 1.5 * vbar * (1.0 - (y / hs).powi(2));
            assert!(
                (u[dofs.velocity_dof(n, 0)] - ue).abs() < 1e-10 * vbar,
                "node {n}"
            );
            assert!(u[dofs.velocity_dof(n, 1)].abs() < 1e-10 * vbar, "node {n}");
            below += usize::from(y < 0.0);
        }
        assert_eq!(below, (2 * 8 + 1) * 2 * 3, "lattice rows below the axis");
        // The pressure is linear in x and the same above and below the axis.
        for &(x, y) in &[(0.3e-3, -0.4e-3), (1.1e-3, 0.2e-3), (1.9e-3, -0.01e-3)] {
            let p = f.pressure_of(u, x, y).unwrap();
            let pe = 3.0 * mu * vbar * (l - x) / (hs * hs);
            assert!((p - pe).abs() < 1e-10 * exact, "p({x}, {y}) = {p} vs {pe}");
        }
        // The flow rate through the outlet is the full channel's 2V̄Hs (Simpson on Q2).
        let out: Vec<[f64; 2]> = (0..=60)
            .map(|k| [l, -hs + 2.0 * hs * k as f64 / 60.0])
            .collect();
        let v = f.velocity_at(&out).unwrap();
        let q: f64 = v
            .windows(2)
            .map(|w| 0.5 * (w[0][0] + w[1][0]) * 2.0 * hs / 60.0)
            .sum();
        assert!(
            (q / (2.0 * vbar * hs) - 1.0).abs() < 1e-3,
            "outlet flow {q:e}"
        );
    }
}

#[test]
fn the_stream_function_sampling_of_a_poiseuille_flow_is_exact_below_the_axis() {
    let ch = full(&straight_channel(0.5e-3, 3e-3));
    let m = mesh(&ch, 20, 4);
    let mut s = settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::None);
    s.sampling = Sampling::StreamFunction;
    let mut f = ChannelFlow::new(&m, s).unwrap();
    f.steady_single_phase().unwrap();
    f.set_initial_steady().unwrap();
    let points: Vec<[f64; 2]> = (0..40)
        .map(|k| {
            [
                0.1e-3 + 0.07e-3 * k as f64,
                (-0.49 + 0.024 * k as f64) * 1e-3,
            ]
        })
        .collect();
    let u = f.velocity_at(&points).unwrap();
    for (p, u) in points.iter().zip(&u) {
        let exact = 1.5e-3 * (1.0 - (p[1] / ch.hs).powi(2));
        assert!(
            (u[0] - exact).abs() < 1e-13 * 1e-3,
            "{p:?}: {u:?} vs {exact}"
        );
        assert!(u[1].abs() < 1e-13 * 1e-3, "{p:?}: v = {}", u[1]);
    }
}

/// Profiles across the channel in `η̂ = y/H(x)`, each with its derivative: `s = (3η̂ − η̂³)/2`
/// (odd, `s(±1) = ±1`, zero slope at the walls: the main flow); `o = η̂(1 − η̂²)²` (odd) and
/// `w = (1 − η̂²)²` (even), both with zero value and slope at `η̂ = ±1`.
fn s(e: f64) -> (f64, f64) {
    (0.5 * (3.0 * e - e * e * e), 1.5 * (1.0 - e * e))
}
fn o(e: f64) -> (f64, f64) {
    (
        e * (1.0 - e * e).powi(2),
        (1.0 - e * e) * (1.0 - 5.0 * e * e),
    )
}
fn w(e: f64) -> (f64, f64) {
    ((1.0 - e * e).powi(2), -4.0 * e * (1.0 - e * e))
}

/// A divergence-free field that does not cross the walls `y = ±H(x)` (ψ is constant on each):
/// `ψ = q [s(η̂) + a(x) o(η̂) + b(x) w(η̂)]`, `a = 0.3 sin kx`, `b = asym · 0.2 cos 2kx`
/// (`k = 2π/L`); mirror-symmetric for `asym = 0`. Returns ψ and the velocity.
#[allow(clippy::type_complexity)]
fn field(
    ch: &Channel,
    asym: f64,
) -> (
    Box<dyn Fn(f64, f64) -> f64 + '_>,
    Box<dyn Fn(f64, f64) -> [f64; 2] + '_>,
) {
    let q = 5e-7;
    let k = 2.0 * std::f64::consts::PI / ch.length;
    let a = move |x: f64| (0.3 * (k * x).sin(), 0.3 * k * (k * x).cos());
    let b = move |x: f64| {
        (
            asym * 0.2 * (2.0 * k * x).cos(),
            -asym * 0.4 * k * (2.0 * k * x).sin(),
        )
    };
    let psi = move |x: f64, y: f64| {
        let e = y / ch.height(x);
        q * (s(e).0 + a(x).0 * o(e).0 + b(x).0 * w(e).0)
    };
    let velocity = move |x: f64, y: f64| {
        let (h, dh) = (ch.height(x), ch.slope(x));
        let e = y / h;
        let ((a0, a1), (b0, b1)) = (a(x), b(x));
        let d_e = s(e).1 + a0 * o(e).1 + b0 * w(e).1; // ∂(ψ/q)/∂η̂
                                                      // u = ∂ψ/∂y = q d_e/H; v = −∂ψ/∂x = −q (a′o + b′w − d_e η̂ H′/H).
        [
            q * d_e / h,
            -q * (a1 * o(e).0 + b1 * w(e).0 - d_e * e * dh / h),
        ]
    };
    (Box::new(psi), Box::new(velocity))
}

/// Points strictly inside the domain, `y/H ∈ (lo, 0.97)`.
fn points(ch: &Channel, n: usize, lo: f64) -> Vec<[f64; 2]> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let x = (0.02 + 0.96 * next()) * ch.length;
            [x, (lo + (0.97 - lo) * next()) * ch.height(x)]
        })
        .collect()
}

/// Through either spline: the quasi-interpolating one's odd ghost on the half channel's axis is
/// what the symmetric data continue to across it, and its wall rule is the same at both walls.
#[test]
fn on_a_symmetric_field_the_full_sampling_is_the_half_sampling() {
    type Build = fn(&QuadMesh) -> StreamFunction;
    let splines: [(&str, Build); 2] = [
        ("interpolating", StreamFunction::new),
        ("quasi-interpolating", StreamFunction::quasi_interpolating),
    ];
    for (name, build) in splines {
        symmetric_field_check(name, build);
    }
}

fn symmetric_field_check(name: &str, build: fn(&QuadMesh) -> StreamFunction) {
    let ch = seed_channel();
    let (psi, _) = field(&ch, 0.0);
    let (mh, mf) = (mesh(&ch, 54, 6), mesh(&full(&ch), 54, 6));
    let up = points(&ch, 200, 0.0);
    let half = build(&mh).sample(&fluxes_of(&mh, &psi), &up);
    let sf = build(&mf);
    let flux = fluxes_of(&mf, &psi);
    let got = sf.sample(&flux, &up);
    let down: Vec<[f64; 2]> = up.iter().map(|p| [p[0], -p[1]]).collect();
    let mirrored = sf.sample(&flux, &down);
    let scale = 1.5 * 5e-7 / ch.h0;
    let mut worst: f64 = 0.0;
    for k in 0..up.len() {
        worst = worst
            .max((got[k][0] - half[k][0]).abs())
            .max((got[k][1] - half[k][1]).abs())
            .max((mirrored[k][0] - got[k][0]).abs())
            .max((mirrored[k][1] + got[k][1]).abs());
    }
    eprintln!("{name}: full vs half sampling of a symmetric field: {worst:.1e} of {scale:.1e} m/s");
    assert!(
        worst < 1e-12 * scale,
        "{name}: full vs half sampling: {worst:e} of {scale:e}"
    );
}

/// Max sampling errors on the meshes `(27, 3) … (216, 24)` of `channel` for the field.
fn sampling_errors(ch: &Channel, asym: f64, lo: f64) -> Vec<f64> {
    let (psi, velocity) = field(ch, asym);
    let pts = points(ch, 300, lo);
    let mut errors = Vec::new();
    for (nx, ny) in [(27, 3), (54, 6), (108, 12), (216, 24)] {
        let m = mesh(ch, nx, ny);
        let got = StreamFunction::new(&m).sample(&fluxes_of(&m, &psi), &pts);
        let e = pts
            .iter()
            .zip(&got)
            .map(|(p, u)| {
                let v = velocity(p[0], p[1]);
                (u[0] - v[0]).hypot(u[1] - v[1])
            })
            .fold(0.0, f64::max);
        errors.push(e);
    }
    errors
}

#[test]
fn the_full_sampling_converges_at_the_half_channels_rate_on_an_asymmetric_field() {
    let ch = seed_channel();
    let half = sampling_errors(&ch, 0.0, 0.0);
    let fullc = sampling_errors(&full(&ch), 1.0, -0.97);
    let (rh, rf) = (rates(&half), rates(&fullc));
    eprintln!("half (symmetric field): max errors {half:?}, rates {rh:.2?}");
    eprintln!("full (asymmetric field): max errors {fullc:?}, rates {rf:.2?}");
    assert!(rh.iter().skip(1).all(|&r| r > 2.8), "half rates {rh:?}");
    assert!(rf.iter().skip(1).all(|&r| r > 2.8), "full rates {rf:?}");
}
