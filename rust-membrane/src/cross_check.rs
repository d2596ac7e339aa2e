//! `capsule cross-check`: the same case with the Rust fluid and with the FEniCSx fluid, and
//! how far apart the two runs are.
//!
//! Both fluids discretise the same weak form (ARCHITECTURE "Discretisation": Eqs. 12–14 with
//! the point forces of Eq. 18 spread and sampled by the same basis), on the same mesh, with
//! the same pair of spaces; only the linear algebra differs (faer's LDLT against PETSc's
//! direct solver). So every quantity of the two runs must agree to round-off amplified by
//! the coupling iterations, far below any discretisation error. A difference above the
//! tolerance is a bug in one of them (a factor, a sign, a boundary condition, a basis).
//!
//! [`run_pair`] runs the case into `OUT/rust` and `OUT/fenicsx` (the FEniCSx server spawned
//! by [`crate::fluid::server_process`], its log `OUT/fenicsx/fluid.log`), then
//! [`compare_runs`] reads the two run directories back (`summary.json`, `timeseries.csv`,
//! the membrane snapshots) and measures, per quantity, the largest relative difference
//! (`compare` has the definitions). Only the discretisations both fluids have are accepted
//! ([`check_discretisation`]).

mod compare;
mod read;

pub use compare::{compare_runs, Comparison, Report, Tolerances};

use crate::fluid::rust_fem::RustFem;
use crate::fluid::server_process::{FenicsxServer, ServerError};
use crate::fluid::zmq_client::{ClientOptions, ZmqFluid};
use crate::fluid::FluidError;
use crate::run::{prepare_run_dir, run_case, RunError};
use capsule_case::case::{Case, Discretisation};
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum CrossCheckError {
    #[error(
        "{}: fluid.discretisation = \"{name}\" exists only in the FEniCSx fluid, so there is \
         nothing to cross-check it against; the cross-check takes \"q2-p1disc\" or \"q2-q1\"",
        case.display()
    )]
    FenicsxOnly { case: PathBuf, name: String },
    #[error("tolerance {name} = {value}: expected a finite number > 0")]
    BadTolerance { name: &'static str, value: f64 },
    #[error("{}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    #[error("{}: writing the mesh for the FEniCSx fluid: {message}", dir.display())]
    Mesh { dir: PathBuf, message: String },
    #[error(transparent)]
    Server(#[from] ServerError),
    // The causes are in the messages, not in `source()`: the chain printed by `capsule`
    // would repeat them.
    #[error("the {which} run stopped ({}): {}", log_note(log.as_deref()), crate::run::error_chain(cause))]
    Run {
        which: &'static str,
        log: Option<PathBuf>,
        cause: RunError,
    },
    #[error("connecting to the FEniCSx fluid server (its log: {}): {cause}", log.display())]
    Connect { log: PathBuf, cause: FluidError },
}

fn log_note(log: Option<&Path>) -> String {
    match log {
        Some(log) => format!("the fluid's log: {}", log.display()),
        None => "in-process fluid".into(),
    }
}

/// The case's pair of spaces, if both fluids have it.
pub fn check_discretisation(case: &Case) -> Result<(), CrossCheckError> {
    let name = match case.fluid.discretisation {
        Discretisation::Q2P1disc | Discretisation::Q2Q1 => return Ok(()),
        Discretisation::Q1Q1Gls => "q1-q1-gls",
        Discretisation::Q3Q2 => "q3-q2",
    };
    Err(CrossCheckError::FenicsxOnly {
        case: case.source.clone(),
        name: name.into(),
    })
}

/// How [`run_pair`] runs the FEniCSx side.
#[derive(Clone, Debug)]
pub struct PairOptions {
    /// MPI processes of the FEniCSx server.
    pub np: usize,
    /// Longest wait for one reply of the server.
    pub fluid_timeout: Duration,
    /// Progress line on stderr.
    pub progress: bool,
}

/// Run `case` with both fluids into `out/rust` and `out/fenicsx` (previous outputs there are
/// replaced) and compare them.
pub fn run_pair(
    case: &Case,
    out: &Path,
    tolerances: Tolerances,
    options: &PairOptions,
) -> Result<Report, CrossCheckError> {
    check_discretisation(case)?;
    tolerances.validate()?;
    let (rust_dir, fenicsx_dir) = (out.join("rust"), out.join("fenicsx"));
    let run_error = |which, log: Option<&Path>| {
        let log = log.map(Path::to_path_buf);
        move |cause| CrossCheckError::Run { which, log, cause }
    };

    prepare_run_dir(&rust_dir, true).map_err(run_error("rust", None))?;
    let mut rust = RustFem::new(case).map_err(|source| CrossCheckError::Run {
        which: "rust",
        log: None,
        cause: RunError::Fluid {
            context: "building the rust fluid".into(),
            source,
        },
    })?;
    run_case(case, &mut rust, &rust_dir, options.progress).map_err(run_error("rust", None))?;
    drop(rust);

    prepare_run_dir(&fenicsx_dir, true).map_err(run_error("fenicsx", None))?;
    let mesh_dir = fenicsx_dir.join("mesh");
    write_mesh(case, &mesh_dir)?;
    let log = fenicsx_dir.join("fluid.log");
    let case_path = std::path::absolute(&case.source).unwrap_or_else(|_| case.source.clone());
    let mut server = FenicsxServer::spawn(&case_path, &mesh_dir, &log, options.np)?;
    let client = ClientOptions {
        timeout: options.fluid_timeout,
        liveness: Some(Box::new(server.liveness())),
        record: None,
    };
    let mut fenicsx = ZmqFluid::connect_with(server.endpoint(), &case_path, &mesh_dir, client)
        .map_err(|cause| CrossCheckError::Connect {
            log: log.clone(),
            cause,
        })?;
    run_case(case, &mut fenicsx, &fenicsx_dir, options.progress)
        .map_err(run_error("fenicsx", Some(&log)))?;
    fenicsx
        .shutdown()
        .map_err(|cause| CrossCheckError::Connect {
            log: log.clone(),
            cause,
        })?;
    server.stop(Duration::from_secs(5));

    compare_runs(&rust_dir, &fenicsx_dir, tolerances)
}

fn write_mesh(case: &Case, dir: &Path) -> Result<(), CrossCheckError> {
    let err = |message: String| CrossCheckError::Mesh {
        dir: dir.to_path_buf(),
        message,
    };
    std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    case.quad_mesh()
        .write_msh(dir.join("mesh.msh"))
        .map_err(|e| err(e.to_string()))
}
