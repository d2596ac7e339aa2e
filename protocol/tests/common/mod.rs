//! Shared helpers of the protocol tests: one sample of every message type, as in the vectors.

use capsule_protocol::{ErrorKind, Message, Point};

/// A circle of `n` points (m) around (0.75 mm, 0) of radius 0.35 mm, the half membrane
/// (θ from 0 to π, both ends on the axis), and the inward pre-stress force at each (N/m).
pub fn circle(n: usize) -> (Vec<Point>, Vec<Point>) {
    let (cx, a, t0h) = (0.75e-3, 0.35045e-3, 1.8985e-2 * 0.35045e-3);
    let dtheta = std::f64::consts::PI / (n - 1) as f64;
    let mut positions = Vec::new();
    let mut forces = Vec::new();
    for j in 0..n {
        let theta = j as f64 * dtheta;
        let (s, c) = theta.sin_cos();
        positions.push([cx + a * c, a * s]);
        // Laplace: a ring under line tension T0·h pulls each node inward with 2 T0 h sin(Δθ/2);
        // end nodes on the axis carry half of it (docs/PHYSICS.md §3). -0.0 tests the sign bit.
        let weight = if j == 0 || j == n - 1 { 0.5 } else { 1.0 };
        let f = weight * 2.0 * t0h * (0.5 * dtheta).sin();
        let fy = if j == 0 || j == n - 1 { -0.0 } else { -f * s };
        forces.push([-f * c, fy]);
    }
    (positions, forces)
}

/// One sample of every message type, named for its vector file.
pub fn samples() -> Vec<(&'static str, Message)> {
    let (positions, forces) = circle(7);
    let velocities: Vec<Point> = positions
        .iter()
        .map(|p| {
            [
                1.5e-3 * (1.0 - (p[1] / 0.5e-3).powi(2)),
                -1.0e-7 * p[0] / 1e-3,
            ]
        })
        .collect();
    vec![
        (
            "hello",
            Message::Hello {
                peer: "capsule-membrane 0.1.0".into(),
            },
        ),
        (
            "configure",
            Message::Configure {
                // An opaque JSON text to the protocol (quotes, a non-ASCII letter and a
                // newline, to pin the escaping down), not a resolved case: the case's own
                // `schema_version` is checked by the server, not by the codec.
                case: "{\"name\": \"fig3 \\\"ä\\\"\",\n  \"time\": {\"dt\": 0.001}}".into(),
                mesh_dir: "/tmp/run/mesh".into(),
                mesh_checksum: "{\"nodes\": 6832, \"sum_x\": 15372.000000000002}".into(),
            },
        ),
        ("initialise", Message::Initialise),
        (
            "solve_step",
            Message::SolveStep {
                dt: 1.0e-3,
                positions,
                forces,
            },
        ),
        ("commit", Message::Commit),
        ("rewind", Message::Rewind),
        ("single_phase_pressure", Message::SinglePhasePressure),
        (
            "write_fields",
            Message::WriteFields {
                dir: "results/fig3".into(),
                step: 125,
                t: 0.125,
            },
        ),
        (
            "checkpoint",
            Message::Checkpoint {
                path: "results/fig3/checkpoint_000125.npz".into(),
            },
        ),
        (
            "restore",
            Message::Restore {
                path: "results/fig3/checkpoint_000125.npz".into(),
            },
        ),
        ("shutdown", Message::Shutdown),
        (
            "hello_reply",
            Message::HelloReply {
                peer: "fenicsx_fluid 0.1 dolfinx 0.5.2".into(),
            },
        ),
        (
            "configured",
            Message::Configured {
                solver: "fenicsx q2-p1disc".into(),
            },
        ),
        (
            "step_result",
            Message::StepResult {
                inlet_pressure: 7.7123456789e0,
                velocities,
            },
        ),
        (
            "pressure",
            Message::Pressure {
                inlet_pressure: 0.2504055,
            },
        ),
        (
            "ok",
            Message::Ok {
                request: "commit".into(),
            },
        ),
        (
            "error",
            Message::Error {
                kind: ErrorKind::SolveFailed,
                message: "solve_step: dt must be > 0 s, got −1e-3\n\t(\"tab\" \\ µ \u{1} \u{7f})"
                    .into(),
            },
        ),
    ]
}
