//! Helpers of the ZeroMQ client tests: start the real Python fluid server as a subprocess,
//! write the CI mesh it reads, the pre-stressed capsule points it is driven with.

#![allow(dead_code)]

use capsule_case::case::Case;
use nalgebra::Vector2;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

pub const PYTHON: &str = "/usr/bin/python3";

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn ci_case() -> PathBuf {
    root().join("cases/ci/fig3_coarse.toml")
}

/// Whether Debian's Python can import `module` (the server needs pyzmq and mpi4py; the real
/// solver dolfinx).
pub fn python_has(module: &str) -> bool {
    Command::new(PYTHON)
        .args(["-c", &format!("import {module}")])
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

static DIRS: AtomicUsize = AtomicUsize::new(0);

/// A fresh private run directory with the CI case's mesh in `mesh/`.
pub fn run_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "capsule-zmq-{}-{}-{tag}",
        std::process::id(),
        DIRS.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(dir.join("mesh")).unwrap();
    write_msh(&Case::from_file(ci_case()).unwrap(), &dir.join("mesh"));
    dir
}

/// `mesh.msh` (MSH 2.2, metres, docs/ARCHITECTURE.md "The mesh") of the case.
pub fn write_msh(case: &Case, dir: &Path) {
    // The same writer as `capsule mesh`, so the server reads exactly the project's file.
    case.quad_mesh().write_msh(dir.join("mesh.msh")).unwrap();
}

/// The fluid server as a child process.
pub struct Server {
    pub child: Option<Child>,
    pub endpoint: String,
    pub log: PathBuf,
    pub dir: PathBuf,
}

impl Server {
    pub fn start(dir: &Path, fluid: &str, timeout_s: f64) -> Server {
        Self::start_with_env(dir, fluid, timeout_s, &[])
    }

    /// [`Server::start`] with extra environment variables (the stand-in's test hooks).
    pub fn start_with_env(dir: &Path, fluid: &str, timeout_s: f64, env: &[(&str, &str)]) -> Server {
        let endpoint = format!("ipc://{}/fluid.ipc", dir.display());
        let log = dir.join("fluid.log");
        let child = Command::new(PYTHON)
            .args(["-m", "fenicsx_fluid.server", "--endpoint", &endpoint])
            .args(["--timeout", &timeout_s.to_string(), "--fluid", fluid])
            .envs(env.iter().copied())
            .env("PYTHONPATH", root().join("fenicsx-fluid"))
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("start /usr/bin/python3 -m fenicsx_fluid.server");
        Server {
            child: Some(child),
            endpoint,
            log,
            dir: dir.to_path_buf(),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    /// Wait until the server has bound its socket (its log says "listening on"), so that a
    /// test's short timeout does not include Python's start-up on a loaded machine.
    pub fn wait_listening(&self, within: std::time::Duration) {
        let start = std::time::Instant::now();
        while !self.log_text().contains("listening on") {
            assert!(
                start.elapsed() < within,
                "the server did not start listening within {within:?}; log:\n{}",
                self.log_text()
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits for the exit status (at most `secs`), killing the server if it overstays.
    pub fn wait(&mut self, secs: f64) -> Option<i32> {
        let mut child = self.child.take()?;
        let start = std::time::Instant::now();
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                return status.code();
            }
            if start.elapsed().as_secs_f64() > secs {
                let _ = child.kill();
                let _ = child.wait();
                return None;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The half membrane of the case at rest and its pre-stress forces (ring of line tension
/// `T0·h`: `2 T0 h sin(Δθ/2)` inward per node, half at the two axis nodes).
pub fn capsule_points(case: &Case, n: usize) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
    let c = case.capsules.first().unwrap();
    let dtheta = std::f64::consts::PI / (n - 1) as f64;
    let line_tension = c.pre_stress * c.thickness;
    (0..n)
        .map(|j| {
            let normal = Vector2::new((j as f64 * dtheta).cos(), (j as f64 * dtheta).sin());
            let half = if j == 0 || j == n - 1 { 0.5 } else { 1.0 };
            let f = half * 2.0 * line_tension * (0.5 * dtheta).sin();
            (
                Vector2::new(c.centre_x, 0.0) + c.radius * normal,
                -f * normal,
            )
        })
        .unzip()
}

/// Whether a test that needs Debian's Python with `module` must stop here: `false` when the
/// modules import. When they do not, the test FAILS with the reason, unless the explicit
/// switch `CAPSULE_ALLOW_SKIP=1` is set (README "Tests"; CI never sets it): then it says
/// SKIPPED and the caller returns.
pub fn skip_without(module: &str) -> bool {
    if python_has(module) {
        return false;
    }
    let why = format!("{PYTHON} cannot import {module}: the fluid server cannot run here");
    if std::env::var("CAPSULE_ALLOW_SKIP").as_deref() == Ok("1") {
        eprintln!("SKIPPED (CAPSULE_ALLOW_SKIP=1): {why}");
        return true;
    }
    panic!("{why} (install python3-dolfinx python3-zmq, or set CAPSULE_ALLOW_SKIP=1 to skip)");
}
