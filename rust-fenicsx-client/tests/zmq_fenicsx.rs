//! The Rust client against the real FEniCSx fluid: `/usr/bin/python3 -m
//! fenicsx_fluid.server` with the dolfinx `FluidSolver` on the CI mesh (9×81,
//! `cases/ci/fig3_coarse.toml`), driven through the `FluidSolver` trait only. Skipped, with a
//! message, when Debian's Python has no dolfinx.

mod zmq_common;

use capsule_case::case::Case;
use capsule_coupling::fluid::{FluidError, FluidSolver};
use capsule_fenicsx::{ClientOptions, ZmqFluid};
use capsule_protocol::ErrorKind;
use std::time::Duration;
use zmq_common::*;

#[test]
fn fenicsx_server_through_the_trait() {
    if skip_without("dolfinx, zmq, mpi4py") {
        return;
    }
    let dir = run_dir("fenicsx");
    let mut server = Server::start(&dir, "fenicsx", 60.0);
    let case = Case::from_file(ci_case()).unwrap();
    let mut fluid = ZmqFluid::connect_with(
        &server.endpoint,
        &case,
        &dir.join("mesh"),
        ClientOptions {
            timeout: Duration::from_secs(120),
            liveness: Some(Box::new(server.child.take().unwrap())),
            ..ClientOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}\n{}", server.log_text()));
    assert!(fluid.name().starts_with("fenicsx"), "{}", fluid.name());

    // steady single-phase inlet pressure: within 2 % of lubrication (docs/PHYSICS.md §5 reference
    // 0.2504 Pa against 0.2458 Pa on finer meshes)
    let lub = case
        .channel
        .lubrication_pressure_drop(case.fluid.viscosity, case.flow.mean_velocity);
    let p_sp = fluid.single_phase_pressure().unwrap();
    assert!((p_sp / lub - 1.0).abs() < 0.02, "{p_sp} vs {lub}");

    let (x, f) = capsule_points(&case, case.capsules.first().unwrap().points);
    let dt = case.time.dt;
    fluid.initialise().unwrap();
    let first = fluid.solve_step(dt, &x, &f).unwrap();
    // a second trial from the same committed state, after a rewind, is identical
    fluid.rewind().unwrap();
    assert_eq!(fluid.solve_step(dt, &x, &f).unwrap(), first);
    fluid.commit().unwrap();
    let second = fluid.solve_step(dt, &x, &f).unwrap();
    fluid.commit().unwrap();
    // start-up from rest (docs/PHYSICS.md §4): a large positive spike that decays toward steady
    assert!(first.inlet_pressure > second.inlet_pressure, "{first:?}");
    assert!(second.inlet_pressure > p_sp);
    // the liquid starts to move the capsule downstream: mean u_x > 0, all finite
    let mean_u: f64 = first.velocities.iter().map(|u| u.x).sum::<f64>() / x.len() as f64;
    assert!(
        mean_u > 0.0
            && first
                .velocities
                .iter()
                .all(|u| u.x.is_finite() && u.y.is_finite())
    );

    let ck = dir.join("ck.npz");
    fluid.checkpoint(&ck).unwrap();
    let third = fluid.solve_step(dt, &x, &f).unwrap();
    fluid.commit().unwrap();
    fluid.restore(&ck).unwrap();
    assert_eq!(fluid.solve_step(dt, &x, &f).unwrap(), third);
    fluid.commit().unwrap();

    fluid.write_fields(&dir, 3, 3.0 * dt).unwrap();
    assert!(dir.join("fields").is_dir(), "no fields/ written");
    fluid.shutdown().unwrap();
    let log = server.log_text();
    assert!(log.contains("shutdown after"), "{log}");
}

/// The client sends the checksum of the case's mesh; a server whose mesh directory holds
/// another mesh with the same cells (another throat height) refuses `configure` with kind
/// `bad_mesh`, naming the mesh file and the differing sums, before any step.
#[test]
fn a_mesh_that_is_not_the_cases_is_refused_at_configure() {
    if skip_without("dolfinx, zmq, mpi4py") {
        return;
    }
    let dir = run_dir("othermesh");
    let case = Case::from_file(ci_case()).unwrap();
    let text = std::fs::read_to_string(ci_case())
        .unwrap()
        .replace("h0 = 0.215e-3", "h0 = 0.25e-3");
    let other = Case::from_str(&text, "other.toml").unwrap();
    assert_eq!(other.mesh, case.mesh);
    write_msh(&other, &dir.join("mesh"));
    let mut server = Server::start(&dir, "fenicsx", 60.0);
    let err = ZmqFluid::connect(
        &server.endpoint,
        &case,
        &dir.join("mesh"),
        Duration::from_secs(120),
    )
    .err()
    .expect("a mesh of another channel must be refused");
    match &err {
        FluidError::Refused {
            request: "configure",
            kind: ErrorKind::BadMesh,
            message,
        } => assert!(
            message.contains(&dir.join("mesh/mesh.msh").display().to_string())
                && message.contains("sum_y"),
            "{message}"
        ),
        other => panic!("{other:?}\n{}", server.log_text()),
    }
    assert_eq!(err.kind(), ErrorKind::BadMesh);
    // the dropped client told the server to exit
    assert_eq!(server.wait(20.0), Some(0), "{}", server.log_text());
}
