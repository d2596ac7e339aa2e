//! The fluids a run can use, built in one place for `capsule run`, `capsule cross-check` and
//! the runs of a sweep: [`Fluid::open`] takes the case, the run directory and a
//! [`FluidChoice`], and returns the fluid behind the `FluidSolver` trait together with what
//! it needs to live (the FEniCSx server process it started, if any).
//!
//! - `rust`: the in-process FEM solver ([`rust_fem::RustFem`]), recorded through
//!   `Recording` with `--record`;
//! - `sharp`: the sharp-interface reference ([`sharp::SharpStokes`]), quasi-steady Stokes
//!   with the membrane's load held exactly on it, for the accuracy of the other two;
//! - `fenicsx`: the FEniCSx server over ZeroMQ. Without an endpoint the server is started
//!   here (`capsule_fenicsx::server_process`: a private ipc endpoint, its own process group,
//!   torn down when the [`Fluid`] is closed or dropped), on the mesh of the run directory
//!   (`RUN/mesh/mesh.msh`, written from the case before every run, so that a changed case
//!   never meets an old mesh). With `--endpoint` the server is someone else's. Either way
//!   the mesh the server is to read (`--mesh-dir`) is read back here and checked against the
//!   case's checksum, and the server is configured with the resolved case and that checksum,
//!   which it compares with the mesh it loaded (protocol/README.md "configure"): both sides
//!   check the mesh before the first step of every run.

pub mod rust_fem;
pub mod sharp;

use capsule_case::case::{Case, KinkCorrection};
use capsule_case::mesh::{MeshChecksum, QuadMesh};
use capsule_coupling::fluid::recording::Recording;
use capsule_coupling::fluid::{FluidError, FluidSolver};
use capsule_fenicsx::server_process::{FenicsxServer, ServerError, ServerOptions};
use capsule_fenicsx::{ClientOptions, Pid, ZmqFluid};
use rust_fem::RustFem;
use sharp::SharpStokes;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Which fluid solver (`--fluid`): the one list of names for the command line, the
/// summaries and the sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FluidKind {
    /// The in-process Rust FEM solver.
    Rust,
    /// The FEniCSx (dolfinx) server over ZeroMQ.
    Fenicsx,
    /// The sharp-interface reference: quasi-steady Stokes with the membrane exact (the
    /// single layer plus a smooth FE correction); cases with `fluid.inertia = "none"`.
    Sharp,
}

impl FluidKind {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FluidKind::Rust => "rust",
            FluidKind::Fenicsx => "fenicsx",
            FluidKind::Sharp => "sharp",
        }
    }
}

/// How to reach or start the FEniCSx server.
#[derive(Clone, Debug)]
pub struct FenicsxChoice {
    /// A server already listening there (started by someone else), else one is started.
    pub endpoint: Option<String>,
    /// The mesh directory the server reads; default `RUN/mesh`.
    pub mesh_dir: Option<PathBuf>,
    /// MPI processes of a server started here.
    pub np: usize,
    /// Pid of a server started by someone else, to notice at once when it dies.
    pub pid: Option<u32>,
    /// The server's log; default `RUN/fluid.log` for a server started here.
    pub log: Option<PathBuf>,
    /// Longest wait for one reply (a solve, or the set-up at `configure`).
    pub timeout: Duration,
    /// Append to the server's log instead of truncating it (a restart).
    pub append_log: bool,
}

impl Default for FenicsxChoice {
    fn default() -> Self {
        FenicsxChoice {
            endpoint: None,
            mesh_dir: None,
            np: 1,
            pid: None,
            log: None,
            timeout: capsule_fenicsx::DEFAULT_TIMEOUT,
            append_log: false,
        }
    }
}

/// The fluid of a run as the command line chose it.
#[derive(Clone, Debug)]
pub struct FluidChoice {
    pub kind: FluidKind,
    pub fenicsx: FenicsxChoice,
    /// Record every exchange with the fluid to this file (`capsule replay FILE`).
    pub record: Option<PathBuf>,
}

impl FluidChoice {
    pub fn new(kind: FluidKind) -> Self {
        FluidChoice {
            kind,
            fenicsx: FenicsxChoice::default(),
            record: None,
        }
    }
}

/// Why a fluid could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum FluidSetupError {
    #[error("{}: building the rust fluid: {cause}", case.display())]
    Rust { case: PathBuf, cause: FluidError },
    #[error("building the sharp fluid: {cause}")]
    Sharp { case: PathBuf, cause: FluidError },
    #[error("--record {}: {cause}", path.display())]
    Record { path: PathBuf, cause: FluidError },
    #[error(
        "{}: coupling.kink_correction = \"field\": the FEniCSx fluid expects \"none\" or \
         \"local\" (the kink field is built in the Rust fluid only: run it with --fluid rust)",
        case.display()
    )]
    KinkFieldRustOnly { case: PathBuf },
    #[error("--np {0}: expected at least 1 process")]
    ProcessCount(usize),
    #[error("{}: {message}", dir.display())]
    Mesh { dir: PathBuf, message: String },
    #[error("starting the FEniCSx server: {0}")]
    Server(#[from] ServerError),
    #[error("{context}: {cause}")]
    Connect { context: String, cause: FluidError },
}

/// A fluid ready for a run, with the server process it owns (if it started one).
pub struct Fluid {
    solver: Box<dyn FluidSolver>,
    server: Option<FenicsxServer>,
    description: String,
    log: Option<PathBuf>,
}

impl Fluid {
    /// Build the fluid `choice` names for `case`, running in `run_dir` (created if needed).
    pub fn open(
        case: &Case,
        run_dir: &Path,
        choice: &FluidChoice,
    ) -> Result<Self, FluidSetupError> {
        match choice.kind {
            FluidKind::Rust => {
                let fluid = RustFem::new(case).map_err(|cause| FluidSetupError::Rust {
                    case: case.source.clone(),
                    cause,
                })?;
                Self::in_process(fluid, case, choice, "the rust fluid")
            }
            FluidKind::Fenicsx => Self::open_fenicsx(case, run_dir, choice),
            FluidKind::Sharp => {
                let fluid = SharpStokes::new(case).map_err(|cause| FluidSetupError::Sharp {
                    case: case.source.clone(),
                    cause,
                })?;
                Self::in_process(fluid, case, choice, "the sharp fluid")
            }
        }
    }

    /// An in-process fluid, recorded when `choice` says so.
    fn in_process<F: FluidSolver + 'static>(
        fluid: F,
        case: &Case,
        choice: &FluidChoice,
        description: &str,
    ) -> Result<Self, FluidSetupError> {
        let solver: Box<dyn FluidSolver> = match &choice.record {
            Some(path) => Box::new(Recording::create(fluid, path, case).map_err(|cause| {
                FluidSetupError::Record {
                    path: path.clone(),
                    cause,
                }
            })?),
            None => Box::new(fluid),
        };
        Ok(Fluid {
            solver,
            server: None,
            description: description.into(),
            log: None,
        })
    }

    fn open_fenicsx(
        case: &Case,
        run_dir: &Path,
        choice: &FluidChoice,
    ) -> Result<Self, FluidSetupError> {
        let f = &choice.fenicsx;
        if case.coupling.kink_correction == KinkCorrection::Field {
            return Err(FluidSetupError::KinkFieldRustOnly {
                case: case.source.clone(),
            });
        }
        if f.np == 0 {
            return Err(FluidSetupError::ProcessCount(0));
        }
        let mesh_dir = f.mesh_dir.clone().unwrap_or_else(|| run_dir.join("mesh"));
        if f.mesh_dir.is_none() {
            write_mesh(case, &mesh_dir)?;
        }
        check_mesh(case, &mesh_dir)?;
        let server = match &f.endpoint {
            Some(_) => None,
            None => {
                let log = f.log.clone().unwrap_or_else(|| run_dir.join("fluid.log"));
                let options = ServerOptions {
                    append_log: f.append_log,
                    ..ServerOptions::new(f.np)
                };
                Some(FenicsxServer::spawn_with(&log, &options)?)
            }
        };
        let endpoint = match (&f.endpoint, &server) {
            (Some(endpoint), _) => endpoint.clone(),
            (None, Some(server)) => server.endpoint().to_string(),
            (None, None) => unreachable!("a server is started when no endpoint is given"),
        };
        let log = f
            .log
            .clone()
            .or_else(|| server.as_ref().map(|s| s.log().to_path_buf()));
        let liveness = match (f.pid, &server) {
            (Some(pid), _) => Some(Pid(pid)),
            (None, Some(server)) => Some(server.liveness()),
            (None, None) => None,
        };
        let description = match &log {
            Some(log) => format!("FEniCSx fluid at {endpoint} (its log: {})", log.display()),
            None => format!("FEniCSx fluid at {endpoint}"),
        };
        let options = ClientOptions {
            timeout: f.timeout,
            liveness: liveness.map(|p| Box::new(p) as _),
            record: choice.record.clone(),
            ..ClientOptions::default()
        };
        let client =
            ZmqFluid::connect_with(&endpoint, case, &mesh_dir, options).map_err(|cause| {
                FluidSetupError::Connect {
                    context: description.clone(),
                    cause,
                }
            })?;
        Ok(Fluid {
            solver: Box::new(client),
            server,
            description,
            log,
        })
    }

    /// The fluid, for the run.
    pub fn solver(&mut self) -> &mut dyn FluidSolver {
        self.solver.as_mut()
    }

    /// "the rust fluid", or "FEniCSx fluid at ENDPOINT (its log: LOG)", for messages.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The fluid server's log, if there is a server.
    pub fn log(&self) -> Option<&Path> {
        self.log.as_deref()
    }

    /// End the session (a server is told to exit, and one started here is waited for).
    pub fn close(mut self) -> Result<(), FluidError> {
        let result = self.solver.close();
        if let Some(server) = self.server.as_mut() {
            server.stop(Duration::from_secs(5));
        }
        result
    }
}

/// Write the case's mesh (`mesh.msh`) into `dir`.
pub fn write_mesh(case: &Case, dir: &Path) -> Result<(), FluidSetupError> {
    let err = |message: String| FluidSetupError::Mesh {
        dir: dir.to_path_buf(),
        message,
    };
    std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    case.quad_mesh()
        .write_msh(dir.join("mesh.msh"))
        .map_err(|e| err(e.to_string()))
}

/// The mesh in `dir` must be the case's: same structured mesh, checksum within 1e-12.
pub fn check_mesh(case: &Case, dir: &Path) -> Result<(), FluidSetupError> {
    let path = dir.join("mesh.msh");
    let err = |message: String| FluidSetupError::Mesh {
        dir: dir.to_path_buf(),
        message,
    };
    let found = QuadMesh::read_msh(&path).map_err(|e| err(e.to_string()))?;
    let expected = case.quad_mesh();
    let differences = MeshChecksum::of(&found).differences(&MeshChecksum::of(&expected), 1e-12);
    if differences.is_empty() {
        Ok(())
    } else {
        Err(err(format!(
            "mesh.msh is not the mesh of {} ({}); write it with `capsule mesh {} -o {}`",
            case.source.display(),
            differences.join("; "),
            case.source.display(),
            dir.display()
        )))
    }
}
