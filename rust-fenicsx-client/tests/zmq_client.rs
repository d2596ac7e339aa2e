//! The ZeroMQ client [`ZmqFluid`] against the real Python server (`python3 -m
//! fenicsx_fluid.server`) with its analytic stand-in fluid: replies equal the stand-in's
//! closed form, errors map to the right `FluidError` and kind, a killed server is reported
//! within 10 s, the hang rule (a server that works however long survives, a stopped or
//! CPU-less one is reported within the stall limit), malformed input gets an error reply,
//! SIGTERM ends the server with status 0, and a recorded session replays. The real dolfinx
//! solver over the wire is `zmq_fenicsx.rs`.

mod zmq_common;

use capsule_case::case::Case;
use capsule_coupling::fluid::{FluidError, FluidSolver};
use capsule_fenicsx::{ClientOptions, Pid, Replay, ZmqFluid};
use capsule_protocol::{decode, encode, ErrorKind, Message};
use nalgebra::Vector2;
use std::process::Command;
use std::time::{Duration, Instant};
use zmq_common::*;

const STAND_IN: &str = "analytic-stand-in";

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

fn connect(server: &Server, options: ClientOptions) -> ZmqFluid {
    ZmqFluid::connect_with(
        &server.endpoint,
        &Case::from_file(ci_case()).unwrap(),
        &server.dir.join("mesh"),
        options,
    )
    .unwrap_or_else(|e| panic!("connect: {e}\nserver log:\n{}", server.log_text()))
}

/// The stand-in's closed form (`fenicsx_fluid.server.AnalyticStandInFluid`) at time `t`.
fn closed_form(
    case: &Case,
    x: &[Vector2<f64>],
    f: &[Vector2<f64>],
    t: f64,
) -> (Vec<Vector2<f64>>, f64) {
    let (mu, hs, vbar) = (
        case.fluid.viscosity,
        case.channel.hs,
        case.flow.mean_velocity,
    );
    let s = 1.0 - (-t / case.viscous_time()).exp();
    let u = x
        .iter()
        .zip(f)
        .map(|(x, f)| {
            f / (4.0 * std::f64::consts::PI * mu)
                + Vector2::new(s * 1.5 * vbar * (1.0 - (x.y / hs).powi(2)), 0.0)
        })
        .collect();
    let p_lub = case.channel.lubrication_pressure_drop(mu, vbar);
    (u, s * p_lub + f.iter().map(|f| f.x).sum::<f64>() / hs)
}

fn assert_close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
        "{what}: {a:e} vs {b:e}"
    );
}

#[test]
fn session_with_the_stand_in_matches_its_closed_form() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("session");
    let mut server = Server::start(&dir, STAND_IN, 30.0);
    let case = Case::from_file(ci_case()).unwrap();
    let mut fluid = connect(
        &server,
        ClientOptions {
            liveness: Some(Box::new(Pid(server.pid()))),
            ..ClientOptions::default()
        },
    );
    assert!(fluid.name().contains("stand-in"), "{}", fluid.name());
    let p_lub = case
        .channel
        .lubrication_pressure_drop(case.fluid.viscosity, case.flow.mean_velocity);
    assert_close(
        fluid.single_phase_pressure().unwrap(),
        p_lub,
        "single-phase",
    );

    let (x, f) = capsule_points(&case, 238);
    let dt = case.time.dt;
    fluid.initialise().unwrap();
    // commit without a trial is refused by the server as a bad request, kind and all
    match fluid.commit() {
        Err(FluidError::Refused {
            request: "commit",
            kind: ErrorKind::BadRequest,
            message,
        }) => assert!(message.contains("no trial"), "{message}"),
        other => panic!("commit without trial: {other:?}"),
    }
    let first = fluid.solve_step(dt, &x, &f).unwrap();
    assert_eq!(
        fluid.solve_step(dt, &x, &f).unwrap(),
        first,
        "trials are from the committed state"
    );
    fluid.rewind().unwrap();
    for step in 1..=3 {
        let r = fluid.solve_step(dt, &x, &f).unwrap();
        fluid.commit().unwrap();
        let (u, p) = closed_form(&case, &x, &f, step as f64 * dt);
        assert_close(r.inlet_pressure, p, "inlet pressure");
        for (a, b) in r.velocities.iter().zip(&u) {
            assert_close(a.x, b.x, "u");
            assert_close(a.y, b.y, "v");
        }
    }
    fluid.write_fields(&dir, 3, 3.0 * dt).unwrap();
    assert!(dir.join("fields/stand_in_000003.json").exists());

    // checkpoint after 3 steps, step on, restore: the 4th step comes out again
    let ck = dir.join("checkpoint.npz");
    fluid.checkpoint(&ck).unwrap();
    let fourth = fluid.solve_step(dt, &x, &f).unwrap();
    fluid.commit().unwrap();
    fluid.restore(&ck).unwrap();
    assert_eq!(fluid.solve_step(dt, &x, &f).unwrap(), fourth);

    // a point outside the channel comes back as PointOutside with its coordinates
    let mut outside = x.clone();
    outside[5].y += 1e-3;
    match fluid.solve_step(dt, &outside, &f) {
        Err(FluidError::PointOutside { x: px, y: py }) => {
            assert_eq!((px, py), (outside[5].x, outside[5].y))
        }
        other => panic!("point outside: {other:?}"),
    }
    fluid.shutdown().unwrap();
    assert_eq!(server.wait(10.0), Some(0), "{}", server.log_text());
}

/// A server killed while the client waits for a solve: reported as `Peer` fast, by the socket
/// monitor alone (no liveness check), and by the liveness check of the child process.
#[test]
fn killed_server_is_reported_within_10_s() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let case = Case::from_file(ci_case()).unwrap();
    let (x, f) = capsule_points(&case, 238);
    for with_child in [false, true] {
        let dir = run_dir("kill");
        let mut server = Server::start(&dir, STAND_IN, 30.0);
        let pid = server.pid();
        let liveness: Option<Box<dyn capsule_fenicsx::PeerLiveness>> = if with_child {
            Some(Box::new(server.child.take().unwrap()))
        } else {
            None
        };
        let mut fluid = connect(
            &server,
            ClientOptions {
                timeout: Duration::from_secs(60),
                liveness,
                ..ClientOptions::default()
            },
        );
        fluid.initialise().unwrap();
        fluid.solve_step(1e-3, &x, &f).unwrap();
        // freeze the server so the next request hangs, then kill it mid-wait
        signal(pid, "-STOP");
        let killer = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(500));
            signal(pid, "-KILL");
        });
        let start = Instant::now();
        let err = fluid.solve_step(1e-3, &x, &f).unwrap_err();
        let waited = start.elapsed();
        killer.join().unwrap();
        match &err {
            FluidError::Peer(m) => assert!(
                m.contains("exited") && m.contains("solve_step"),
                "with_child = {with_child}: {m}"
            ),
            other => panic!("{other:?}"),
        }
        assert!(waited < Duration::from_secs(10), "noticed after {waited:?}");
        eprintln!("with_child = {with_child}: killed server noticed after {waited:?}: {err}");
        // and every later call says so at once
        assert!(matches!(fluid.commit(), Err(FluidError::Peer(_))));
        drop(fluid);
        drop(server);
    }
}

/// A server that works, however long, is waited for: the 4th `solve_step` of the stand-in
/// spins the CPU for 7 s, longer than the stall limit (3 s here) and the 5 s the old
/// adaptive deadline allowed after 3 quick replies; it is answered.
#[test]
fn a_slow_but_working_server_is_waited_for() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("slow");
    let server = Server::start_with_env(&dir, STAND_IN, 30.0, &[("CAPSULE_STAND_IN_BUSY", "4:7")]);
    let case = Case::from_file(ci_case()).unwrap();
    let (x, f) = capsule_points(&case, 40);
    let mut fluid = connect(
        &server,
        ClientOptions {
            stall_limit: Duration::from_secs(3),
            liveness: Some(Box::new(Pid(server.pid()))),
            ..ClientOptions::default()
        },
    );
    fluid.initialise().unwrap();
    for _ in 0..3 {
        fluid.solve_step(1e-3, &x, &f).unwrap();
    }
    let start = Instant::now();
    let slow = fluid.solve_step(1e-3, &x, &f);
    let waited = start.elapsed();
    assert!(slow.is_ok(), "{slow:?}\n{}", server.log_text());
    assert!(waited >= Duration::from_secs(7), "{waited:?}");
    fluid.shutdown().unwrap();
}

/// A server that is alive but never runs while it owes a reply — stopped by SIGSTOP, or
/// sleeping without CPU time — is reported as hung within the stall limit (plus the 1 s
/// sampling), long before the overall timeout of 600 s.
#[test]
fn a_stopped_or_idle_server_is_reported_within_the_stall_limit() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    for how in ["stopped", "sleeping"] {
        let dir = run_dir("hang");
        let env: &[(&str, &str)] = if how == "sleeping" {
            &[("CAPSULE_STAND_IN_BUSY", "1:60:sleep")]
        } else {
            &[]
        };
        let server = Server::start_with_env(&dir, STAND_IN, 30.0, env);
        let case = Case::from_file(ci_case()).unwrap();
        let (x, f) = capsule_points(&case, 40);
        let mut fluid = connect(
            &server,
            ClientOptions {
                stall_limit: Duration::from_secs(3),
                liveness: Some(Box::new(Pid(server.pid()))),
                ..ClientOptions::default()
            },
        );
        fluid.initialise().unwrap();
        if how == "stopped" {
            signal(server.pid(), "-STOP");
        }
        let start = Instant::now();
        let err = fluid.solve_step(1e-3, &x, &f).unwrap_err();
        let waited = start.elapsed();
        if how == "stopped" {
            signal(server.pid(), "-CONT");
        }
        assert!(
            waited >= Duration::from_secs(3) && waited < Duration::from_secs(8),
            "{how}: {waited:?}"
        );
        match &err {
            FluidError::Peer(m) => assert!(
                m.contains("has not run for")
                    && m.contains("`solve_step`")
                    && (how != "stopped" || m.contains("stopped")),
                "{how}: {m}"
            ),
            other => panic!("{how}: {other:?}"),
        }
        assert_eq!(err.kind(), ErrorKind::PeerGone);
        // the connection is unusable from then on
        assert!(matches!(fluid.commit(), Err(FluidError::Peer(_))));
    }
}

/// Without a liveness check the activity is unknown: the overall timeout is the rule.
#[test]
fn without_a_liveness_check_the_timeout_is_the_rule() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("timeout");
    let server = Server::start(&dir, STAND_IN, 30.0);
    server.wait_listening(Duration::from_secs(60)); // the 2 s below are for the hang only
    let mut fluid = connect(
        &server,
        ClientOptions {
            timeout: Duration::from_secs(2),
            ..ClientOptions::default()
        },
    );
    fluid.initialise().unwrap();
    signal(server.pid(), "-STOP");
    let start = Instant::now();
    let err = fluid.commit().unwrap_err();
    let waited = start.elapsed();
    signal(server.pid(), "-CONT");
    assert!(
        waited >= Duration::from_secs(2) && waited < Duration::from_secs(4),
        "{waited:?}"
    );
    match err {
        FluidError::Peer(m) => assert!(
            m.contains("no reply to `commit`") && m.contains("timeout"),
            "{m}"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn malformed_messages_get_error_replies() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("malformed");
    let mut server = Server::start(&dir, STAND_IN, 30.0);
    let ctx = zmq::Context::new();
    let socket = ctx.socket(zmq::REQ).unwrap();
    socket.set_linger(0).unwrap();
    socket.connect(&server.endpoint).unwrap();
    let ask = |frames: Vec<Vec<u8>>| {
        socket.send_multipart(frames, 0).unwrap();
        assert!(socket.poll(zmq::POLLIN, 20_000).unwrap() > 0, "no reply");
        decode(&socket.recv_multipart(0).unwrap()).unwrap()
    };
    let cases: Vec<(Vec<Vec<u8>>, &str)> = vec![
        (vec![b"\xff garbage".to_vec()], "not valid JSON"),
        (
            vec![br#"{"type":"hello","version":1,"peer":"x"}"#.to_vec()],
            "version 1 not supported",
        ),
        (
            vec![
                br#"{"type":"solve_step","version":2,"dt":1e-3,"points":3}"#.to_vec(),
                vec![0; 48],
                vec![0; 40],
            ],
            "array `forces` must be 48 bytes",
        ),
        (
            vec![
                br#"{"type":"solve_step","version":2,"dt":1e-3,"points":1}"#.to_vec(),
                f64::NAN.to_le_bytes().repeat(2),
                vec![0; 16],
            ],
            "not finite",
        ),
    ];
    for (frames, expect) in cases {
        match ask(frames) {
            Message::Error {
                kind: ErrorKind::BadRequest,
                message,
            } => assert!(message.contains(expect), "{message}"),
            other => panic!("{other:?}"),
        }
    }
    // the server is still serving
    let hello = encode(&Message::Hello { peer: "t".into() }).unwrap();
    assert!(matches!(ask(hello), Message::HelloReply { .. }));
    // shutdown is accepted at any time, even before configure
    assert_eq!(
        ask(encode(&Message::Shutdown).unwrap()),
        Message::Ok {
            request: "shutdown".into()
        }
    );
    drop(socket);
    assert_eq!(server.wait(10.0), Some(0));
}

#[test]
fn sigterm_shuts_the_server_down_cleanly() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("sigterm");
    let mut server = Server::start(&dir, STAND_IN, 30.0);
    let mut fluid = connect(&server, ClientOptions::default());
    fluid.initialise().unwrap();
    signal(server.pid(), "-TERM");
    assert_eq!(server.wait(10.0), Some(0), "{}", server.log_text());
    assert!(server.log_text().contains("SIGTERM received"));
    let start = Instant::now();
    assert!(matches!(fluid.commit(), Err(FluidError::Peer(_))));
    assert!(start.elapsed() < Duration::from_secs(5));
}

#[test]
fn recorded_session_replays_and_deviations_are_caught() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("record");
    let mut server = Server::start(&dir, STAND_IN, 30.0);
    let case = Case::from_file(ci_case()).unwrap();
    let (x, f) = capsule_points(&case, 40);
    let record = dir.join("session.rec");
    let mut fluid = connect(
        &server,
        ClientOptions {
            record: Some(record.clone()),
            ..ClientOptions::default()
        },
    );
    let mut live = Vec::new();
    fluid.initialise().unwrap();
    let p_sp = fluid.single_phase_pressure().unwrap();
    for _ in 0..3 {
        live.push(fluid.solve_step(1e-3, &x, &f).unwrap());
        fluid.commit().unwrap();
    }
    fluid.shutdown().unwrap();
    assert_eq!(server.wait(10.0), Some(0));

    let mut replay = Replay::open(&record).unwrap();
    assert!(replay.name().contains("replay"));
    replay.initialise().unwrap();
    assert_eq!(replay.single_phase_pressure().unwrap(), p_sp);
    assert_eq!(replay.solve_step(1e-3, &x, &f).unwrap(), live[0]);
    replay.commit().unwrap();
    // a run that deviates (other forces) is stopped with where and what
    let mut g = f.clone();
    g[7].x *= 1.0 + 1e-6;
    match replay.solve_step(1e-3, &x, &g) {
        Err(FluidError::Other(m)) => assert!(m.contains("forces[7][0]"), "{m}"),
        other => panic!("{other:?}"),
    }
    // a fresh replay follows the whole session, then says it has ended
    let mut replay = Replay::open(&record).unwrap();
    replay.initialise().unwrap();
    replay.single_phase_pressure().unwrap();
    for r in &live {
        assert_eq!(&replay.solve_step(1e-3, &x, &f).unwrap(), r);
        replay.commit().unwrap();
    }
    assert_eq!(replay.remaining(), 1); // the shutdown
    assert!(replay.rewind().is_err());
}

/// Benchmark, not a check: `cargo test --release -p capsule-fenicsx --test zmq_client --
/// --ignored --nocapture round_trip`.
#[test]
#[ignore]
fn round_trip_time_of_solve_step_with_238_points() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("rtt");
    let server = Server::start(&dir, STAND_IN, 30.0);
    let case = Case::from_file(ci_case()).unwrap();
    let (x, f) = capsule_points(&case, 238);
    let mut fluid = connect(&server, ClientOptions::default());
    fluid.initialise().unwrap();
    for _ in 0..200 {
        fluid.solve_step(1e-3, &x, &f).unwrap();
    }
    let mut times: Vec<f64> = (0..5000)
        .map(|_| {
            let start = Instant::now();
            fluid.solve_step(1e-3, &x, &f).unwrap();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    eprintln!(
        "solve_step round trip, 238 points, stand-in server over ipc, {} samples: \
         median {:.3} ms, p99 {:.3} ms, min {:.3} ms, max {:.3} ms",
        times.len(),
        q(0.5),
        q(0.99),
        times[0],
        times[times.len() - 1]
    );
}

#[test]
fn liveness_checks_see_a_dead_process() {
    use capsule_fenicsx::PeerLiveness;
    let mut child = Command::new("sleep").arg("30").spawn().unwrap();
    let mut pid = Pid(child.id());
    assert!(pid.check().is_ok());
    child.kill().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    // killed but not reaped: a zombie, still seen as gone
    let err = pid.check().unwrap_err();
    assert!(err.contains("has exited"), "{err}");
    let err = child.check().unwrap_err();
    assert!(
        err.contains("has exited") && err.contains("signal"),
        "{err}"
    );
    assert!(
        pid.check().unwrap_err().contains("is gone"),
        "reaped: no /proc entry"
    );
}

/// A server that could not start (bad arguments: exit 2) is a `Peer` error naming its exit
/// status at once, not after the timeout; a `configure` with a case of another schema
/// version is refused by kind and name, and the server is still told to exit.
#[test]
fn failed_start_and_a_case_of_another_schema_are_reported_at_once() {
    if skip_without("zmq, mpi4py") {
        return;
    }
    let dir = run_dir("badstart");
    let child = Command::new(PYTHON)
        .args(["-m", "fenicsx_fluid.server", "--endpoint"])
        .arg(format!("ipc://{}/fluid.ipc", dir.display()))
        .args(["--timeout", "-1"])
        .env("PYTHONPATH", root().join("fenicsx-fluid"))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let case = Case::from_file(ci_case()).unwrap();
    let start = Instant::now();
    let err = ZmqFluid::connect_with(
        &format!("ipc://{}/fluid.ipc", dir.display()),
        &case,
        &dir.join("mesh"),
        ClientOptions {
            liveness: Some(Box::new(child)),
            ..ClientOptions::default()
        },
    )
    .err()
    .expect("connect to a server that exited");
    // Noticed by the liveness check, not the timeout (Python's start and exit alone took
    // over 10 s on the loaded machine once).
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    match err {
        FluidError::Peer(m) => assert!(m.contains("exit status: 2") && m.contains("hello"), "{m}"),
        other => panic!("{other:?}"),
    }

    let mut server = Server::start(&dir, STAND_IN, 30.0);
    let ctx = zmq::Context::new();
    let socket = ctx.socket(zmq::REQ).unwrap();
    socket.set_linger(0).unwrap();
    socket.connect(&server.endpoint).unwrap();
    let ask = |m: &Message| {
        socket.send_multipart(encode(m).unwrap(), 0).unwrap();
        assert!(socket.poll(zmq::POLLIN, 60_000).unwrap() > 0, "no reply");
        decode(&socket.recv_multipart(0).unwrap()).unwrap()
    };
    assert!(matches!(
        ask(&Message::Hello { peer: "t".into() }),
        Message::HelloReply { .. }
    ));
    let Message::Configure {
        case: text,
        mesh_dir,
        mesh_checksum,
    } = capsule_fenicsx::configure_request(&case, &dir.join("mesh")).unwrap()
    else {
        unreachable!()
    };
    let current = capsule_case::case::resolved::SCHEMA_VERSION;
    let other = text.replacen(
        &format!("\"schema_version\": {current}"),
        &format!("\"schema_version\": {}", current + 1),
        1,
    );
    assert_ne!(other, text);
    match ask(&Message::Configure {
        case: other,
        mesh_dir,
        mesh_checksum,
    }) {
        Message::Error {
            kind: ErrorKind::BadRequest,
            message,
        } => assert!(
            message.contains(&format!("`schema_version` = {}", current + 1))
                && message.contains(&format!("schema version {current}")),
            "{message}"
        ),
        other => panic!("{other:?}"),
    }
    assert!(matches!(ask(&Message::Shutdown), Message::Ok { .. }));
    assert_eq!(server.wait(10.0), Some(0), "{}", server.log_text());
}
