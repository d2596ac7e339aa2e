//! A capsule carried to the outlet ends the run cleanly (complete, with the reason), before a
//! membrane point can leave the fluid through the outlet.

#[path = "../../rust-coupling/tests/coupling_common.rs"]
mod common;

use capsule::run::run_case;
use capsule_coupling::fluid::fake::{FakeFluid, FakeFluidParams};
use common::*;
use nalgebra::Vector2;

#[test]
fn a_capsule_reaching_the_outlet_ends_the_run_complete_with_the_reason() {
    let dir = scratch_dir("outlet");
    // 0.1 mm per step: the front (at centre_x + a) reaches the last cell column in a few
    // dozen of the 200 steps the case asks for.
    let mut case = seed_case(24, 1e-3, 200, &dir);
    // A straight channel (β = 1): a rigid translation would otherwise run the capsule into
    // the converging wall, which the coupling now rejects.
    case.channel.h0 = case.channel.hs;
    case.flow.initial = capsule_case::case::InitialFlow::Steady;
    let mut fluid = FakeFluid::new(FakeFluidParams {
        translation: Vector2::new(0.1, 0.0),
        mobility: 0.0,
        single_phase_pressure: 0.25,
        pressure_per_force: 0.0,
        startup: None,
    });
    let summary = run_case(&case, &mut fluid, &dir, false).unwrap();
    let capsule = case.capsules[0];
    let last_column = case.channel.length - case.channel.length / case.mesh.nx as f64;
    let front0 = capsule.centre_x + capsule.radius;
    let expected_steps = ((last_column - front0) / 1e-4).ceil() as usize;
    assert!(summary.complete, "{:?}", summary.error);
    // At least the steps to the last column; the step that would carry the front through the
    // outlet is rejected (a point outside the fluid) and retried with dt/2 until it lands
    // inside, in the last column.
    assert!(summary.steps >= expected_steps, "{summary:?}");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    let front: f64 = last.split(',').nth(6).unwrap().parse().unwrap();
    assert!(
        front >= last_column && front <= case.channel.length,
        "front {front}"
    );
    let why = summary.ended_early.expect("the reason is recorded");
    assert!(why.contains("outlet"), "{why}");
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(json.contains("\"ended_early\""), "{json}");
    // The last accepted front is inside the channel.
    assert!(summary.t_s < 200.0 * 1e-3);
}
