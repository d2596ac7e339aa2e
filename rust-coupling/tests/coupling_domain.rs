//! Positions about to be accepted are checked against the fluid domain (the shared mesh): a
//! step that would put a membrane point outside it (here below the symmetry plane) is
//! rejected and retried, never committed. Regression test: the explicit scheme used to
//! accept such a step, and the next step then failed every retry at the same point.

#[path = "coupling_common.rs"]
mod common;

use capsule_case::case::{CouplingScheme, MeshSpec};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_coupling::fluid::fake::{FakeFluid, FakeFluidParams};
use capsule_coupling::Coupler;
use common::*;
use nalgebra::Vector2;

const DT: f64 = 1e-3;

fn mesh() -> QuadMesh {
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    QuadMesh::channel(&channel, &MeshSpec { nx: 81, ny: 9 })
}

/// A flow pushing everything towards (and, near the axis, through) the symmetry plane.
fn downward(v: f64) -> FakeFluid {
    FakeFluid::new(FakeFluidParams {
        translation: Vector2::new(0.0, -v),
        mobility: 0.0,
        single_phase_pressure: 0.25,
        pressure_per_force: 0.0,
        startup: None,
    })
}

#[test]
fn a_step_that_puts_a_point_below_the_symmetry_plane_is_rejected_not_accepted() {
    let (m, x0) = seed_membrane(40);
    for scheme in [CouplingScheme::Explicit, CouplingScheme::IqnIls] {
        let mut s = settings(scheme);
        s.max_retries = 2;
        let mut coupler = Coupler::new(s).with_domain(mesh());
        // 150 µm per step: the point next to the axis (y ≈ 28 µm with 40 points) crosses it
        // at dt, dt/2 and dt/4 alike (37.5 µm), so every attempt fails.
        let mut fluid = downward(0.15);
        let err = coupler
            .advance(&mut fluid, &m, &x0, DT, 1, 0.0)
            .expect_err("no attempt may be accepted");
        let msg = err.to_string();
        assert!(msg.contains("outside the fluid"), "{scheme:?}: {msg}");
        assert_eq!(
            msg.matches("outside the fluid").count(),
            3,
            "{scheme:?}: {msg}"
        );
    }
}

#[test]
fn without_the_domain_the_same_step_is_accepted_below_the_plane() {
    // The control: the check above is what rejects the step.
    let (m, x0) = seed_membrane(40);
    let mut coupler = Coupler::new(settings(CouplingScheme::Explicit));
    let mut fluid = downward(0.15);
    let report = coupler.advance(&mut fluid, &m, &x0, DT, 1, 0.0).unwrap();
    assert!(report.outcome.positions.iter().any(|p| p.y < 0.0));
}

#[test]
fn a_step_inside_the_domain_is_accepted_with_the_check() {
    let (m, x0) = seed_membrane(40);
    let mut coupler = Coupler::new(settings(CouplingScheme::IqnIls)).with_domain(mesh());
    let mut fluid = fake(1e-3, 0.0);
    let report = coupler.advance(&mut fluid, &m, &x0, DT, 1, 0.0).unwrap();
    assert!(report.rejected.is_empty());
    assert!(report
        .outcome
        .positions
        .iter()
        .all(|p| mesh().locate(p.x, p.y).is_some()));
}
