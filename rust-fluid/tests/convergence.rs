//! Convergence with manufactured and exact solutions.
//!
//! 1. Manufactured Stokes solution on the **cosine-mapped** seed channel (non-affine cells):
//!    stream function `ψ = U0 Hs sin X cos Y` (`X = x/Hs`, `Y = y/Hs`), so
//!    `u = −U0 sin X sin Y`, `v = −U0 cos X cos Y` (divergence-free), `p = P0 cos X sin Y`,
//!    body force `f = −μΔu + ∇p = 2μu/Hs² + ∇p`; exact velocity on inlet, wall and symmetry
//!    plane, the exact traction `μ∂u/∂n − p n` on the outlet (gradient form). Errors per mesh
//!    are stored in `tests/data/mms_errors.json`; the test fails when they drift by more than
//!    1 %. Regenerate with `CAPSULE_REGENERATE_MMS=1 cargo test -p capsule-fluid --test
//!    convergence`.
//! 2. Kovasznay flow (steady Navier–Stokes, Re = 40) on a rectangle, exact velocity on three
//!    sides and the exact traction on the outlet, Newton's method: Q2 velocity rate.

mod common;

use capsule_case::case::{Inertia, ViscousForm};
use capsule_fluid::{ChannelFlow, PressureSpace};
use common::*;
use serde_json::{json, Value};

const MMS_MESHES: [(usize, usize); 4] = [(18, 2), (36, 4), (72, 8), (144, 16)];

struct Mms {
    hs: f64,
    u0: f64,
    p0: f64,
    mu: f64,
}

impl Mms {
    fn u(&self, x: f64, y: f64) -> [f64; 2] {
        let (xx, yy) = (x / self.hs, y / self.hs);
        [
            -self.u0 * xx.sin() * yy.sin(),
            -self.u0 * xx.cos() * yy.cos(),
        ]
    }
    fn p(&self, x: f64, y: f64) -> f64 {
        self.p0 * (x / self.hs).cos() * (y / self.hs).sin()
    }
    fn force(&self, x: f64, y: f64) -> [f64; 2] {
        let (xx, yy) = (x / self.hs, y / self.hs);
        let u = self.u(x, y);
        let k = 2.0 * self.mu / (self.hs * self.hs);
        let gp = [
            -self.p0 / self.hs * xx.sin() * yy.sin(),
            self.p0 / self.hs * xx.cos() * yy.cos(),
        ];
        [k * u[0] + gp[0], k * u[1] + gp[1]]
    }
    fn outlet_traction(&self, x: f64, y: f64) -> [f64; 2] {
        let (xx, yy) = (x / self.hs, y / self.hs);
        let dudx = -self.u0 / self.hs * xx.cos() * yy.sin();
        let dvdx = self.u0 / self.hs * xx.sin() * yy.cos();
        [self.mu * dudx - self.p(x, y), self.mu * dvdx]
    }
}

fn mms_errors(pressure: PressureSpace) -> (Vec<f64>, Vec<f64>) {
    let ch = seed_channel();
    let s = settings(pressure, ViscousForm::Gradient, Inertia::None);
    let mms = Mms {
        hs: ch.hs,
        u0: 1e-3,
        p0: s.viscosity * 1e-3 / ch.hs,
        mu: s.viscosity,
    };
    let mut ev = Vec::new();
    let mut ep = Vec::new();
    for (nx, ny) in MMS_MESHES {
        let mut f = ChannelFlow::new(&mesh(&ch, nx, ny), s).unwrap();
        f.set_exact_dirichlet(&DIRICHLET, &|x, y| mms.u(x, y));
        f.add_body_force(&|x, y| mms.force(x, y));
        f.add_outlet_traction(&|x, y| mms.outlet_traction(x, y));
        let x = f.solve_steady(&[], &[]).unwrap();
        ev.push(f.velocity_l2_error(&x, &|x, y| mms.u(x, y)));
        ep.push(f.pressure_l2_error(&x, &|x, y| mms.p(x, y)));
    }
    (ev, ep)
}

fn data_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mms_errors.json")
}

#[test]
fn manufactured_stokes_on_the_cosine_mesh_converges_at_the_element_rates() {
    let mut stored = json!({
        "problem": "Stokes MMS on the seed channel, gradient form, 4x4 Gauss; L2 errors in SI",
        "meshes": MMS_MESHES.iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>(),
    });
    // (pressure space, minimum velocity rate, minimum pressure rate)
    let cases = [
        (PressureSpace::Q1, 2.9, 1.9),
        (PressureSpace::P1Disc, 2.9, 1.9),
    ];
    let mut results = Vec::new();
    for (space, rv, rp) in cases {
        let (ev, ep) = mms_errors(space);
        let (sv, sp) = (rates(&ev), rates(&ep));
        eprintln!(
            "{}: velocity {ev:?} rates {sv:.3?}; pressure {ep:?} rates {sp:.3?}",
            space.name()
        );
        assert!(
            sv.iter().all(|&r| r >= rv),
            "{} velocity rates {sv:?}",
            space.name()
        );
        assert!(
            sp.iter().all(|&r| r >= rp),
            "{} pressure rates {sp:?}",
            space.name()
        );
        stored[space.name()] = json!({"velocity_l2": ev, "pressure_l2": ep});
        results.push((space, ev, ep));
    }
    if std::env::var_os("CAPSULE_REGENERATE_MMS").is_some() {
        std::fs::write(
            data_path(),
            serde_json::to_string_pretty(&stored).unwrap() + "\n",
        )
        .unwrap();
        return;
    }
    let text = std::fs::read_to_string(data_path()).expect(
        "tests/data/mms_errors.json is missing: run with CAPSULE_REGENERATE_MMS=1 to create it",
    );
    let reference: Value = serde_json::from_str(&text).unwrap();
    for (space, ev, ep) in results {
        for (key, errs) in [("velocity_l2", ev), ("pressure_l2", ep)] {
            let refs = reference[space.name()][key]
                .as_array()
                .expect("stored errors");
            assert_eq!(refs.len(), errs.len());
            for (e, r) in errs.iter().zip(refs) {
                let r = r.as_f64().unwrap();
                assert!(
                    (e / r - 1.0).abs() <= 0.01,
                    "{} {key}: {e:e} drifted from {r:e}",
                    space.name()
                );
            }
        }
    }
}

#[test]
fn kovasznay_flow_with_newton_converges_at_the_q2_rate() {
    let k = Kovasznay::new(40.0);
    let ch = straight_channel(1.0, 2.0);
    for space in [PressureSpace::Q1, PressureSpace::P1Disc] {
        let mut s = settings(space, ViscousForm::Gradient, Inertia::Full);
        s.density = 1.0;
        s.viscosity = 1.0 / k.re;
        let mut ev = Vec::new();
        let mut ep = Vec::new();
        for n in [4, 8, 16, 32] {
            let mut f = ChannelFlow::new(&mesh(&ch, 2 * n, n), s).unwrap();
            f.set_exact_dirichlet(&DIRICHLET, &|x, y| k.u(x, y));
            f.add_outlet_traction(&|x, y| k.outlet_traction(x, y));
            let x = f.solve_steady(&[], &[]).unwrap();
            ev.push(f.velocity_l2_error(&x, &|x, y| k.u(x, y)));
            ep.push(f.pressure_l2_error(&x, &|x, _| k.p(x)));
        }
        let (sv, sp) = (rates(&ev), rates(&ep));
        eprintln!(
            "Kovasznay {}: velocity {ev:?} rates {sv:.3?}; pressure {ep:?} rates {sp:.3?}",
            space.name()
        );
        // The asymptotic rate: the finest pair.
        assert!(sv[2] >= 2.8, "{} velocity rates {sv:?}", space.name());
        assert!(
            sv.iter().all(|&r| r > 2.0),
            "{} velocity rates {sv:?}",
            space.name()
        );
        assert!(sp[2] >= 1.8, "{} pressure rates {sp:?}", space.name());
    }
}
