//! The errors of `capsule run`: each names what failed (the step and time, the file, the
//! checkpoint) and keeps its cause as `source`, printed once by [`error_chain`]; and
//! [`RunError::facts`], its machine-readable side for `summary.json` (`error_kind` of the one
//! list `capsule_protocol::ErrorKind`, protocol/README.md "Error kinds").

use capsule_coupling::fluid::FluidError;
use capsule_coupling::{AttemptFailure, CouplingError};
use capsule_membrane::MembraneError;
use capsule_protocol::ErrorKind;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(
        "interrupted by a signal (SIGINT or SIGTERM) before step {step} (t = {t:e} s); what was \
         written so far is valid (continue from a checkpoint with --restart)"
    )]
    Interrupted { step: usize, t: f64 },
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{context}")]
    Fluid {
        context: String,
        #[source]
        source: FluidError,
    },
    #[error(transparent)]
    Coupling(#[from] CouplingError),
    #[error("step {step} (t = {t:e} s)")]
    Membrane {
        step: usize,
        t: f64,
        #[source]
        source: MembraneError,
    },
    /// Two membranes crossed despite the contact repulsion (docs/PHYSICS.md §10).
    #[error(
        "membranes crossed: capsules {first} and {second} intersect at (x, y) = ({:e}, {:e}) m \
         after step {step} (t = {t:e} s), despite the contact repulsion; the outputs up to the \
         step before are valid (raise `contact.strength` or `contact.range`, use more points, \
         or a smaller dt)",
        point[0],
        point[1]
    )]
    Crossed {
        step: usize,
        t: f64,
        /// 1-based capsule numbers, `first < second`.
        first: usize,
        second: usize,
        point: [f64; 2],
    },
    #[error(
        "{}: holds a finished run (summary.json says complete: true); pass --force to \
         overwrite it, or --out to choose another directory",
        dir.display()
    )]
    FinishedRunExists { dir: PathBuf },
    #[error(
        "{}: no checkpoint to restart from (no checkpoint/run.json; a run writes one every \
         output.checkpoint_every steps, and 0 means never)",
        dir.display()
    )]
    NoCheckpoint { dir: PathBuf },
    #[error("{}: the checkpoint is of {what}", dir.display())]
    CheckpointMismatch { dir: PathBuf, what: String },
    #[error("{}: not a usable checkpoint: {reason}", path.display())]
    BadCheckpoint { path: PathBuf, reason: String },
    #[error(
        "{}: has a summary.json that is not a capsule run summary ({reason}); pass --force \
         to overwrite it, or --out to choose another directory",
        dir.display()
    )]
    ForeignRunDirectory { dir: PathBuf, reason: String },
}

/// An error and its causes, `a: b: c` (the causes are not repeated in the messages, so that
/// `{:#}` of the CLI prints each once).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// What `summary.json` says of an error besides its text: the kind, and for a step that
/// failed after its dt/2 retries how many attempts it made (the kind is its last, smallest-dt
/// attempt's), and for a point outside the fluid where it was (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorFacts {
    pub kind: ErrorKind,
    pub attempts: Option<usize>,
    pub point: Option<[f64; 2]>,
}

impl ErrorFacts {
    fn of(kind: ErrorKind) -> Self {
        ErrorFacts {
            kind,
            attempts: None,
            point: None,
        }
    }

    fn of_fluid(e: &FluidError) -> Self {
        match e {
            FluidError::PointOutside { x, y } => ErrorFacts {
                point: Some([*x, *y]),
                ..Self::of(ErrorKind::PointOutside)
            },
            other => Self::of(other.kind()),
        }
    }
}

impl RunError {
    /// The machine-readable side of this error.
    pub fn facts(&self) -> ErrorFacts {
        match self {
            RunError::Interrupted { .. } => ErrorFacts::of(ErrorKind::Interrupted),
            RunError::Io { .. } => ErrorFacts::of(ErrorKind::Io),
            RunError::Fluid { source, .. } => ErrorFacts::of_fluid(source),
            RunError::Coupling(c) => match c {
                CouplingError::Fluid { source, .. } => ErrorFacts::of_fluid(source),
                CouplingError::Diverged { .. } => ErrorFacts::of(ErrorKind::Diverged),
                CouplingError::NonFinite { .. } => ErrorFacts::of(ErrorKind::NonFinite),
                CouplingError::StepFailed { attempts, .. } => {
                    let last = attempts.last().map(|a| &a.failure);
                    let (kind, point) = match last {
                        Some(AttemptFailure::NotConverged) | None => {
                            (ErrorKind::NotConverged, None)
                        }
                        Some(AttemptFailure::NonFinite { .. }) => (ErrorKind::NonFinite, None),
                        Some(AttemptFailure::IterateDiverged { .. }) => (ErrorKind::Diverged, None),
                        Some(AttemptFailure::PointOutside { x, y, .. }) => {
                            (ErrorKind::PointOutside, Some([*x, *y]))
                        }
                    };
                    ErrorFacts {
                        kind,
                        attempts: Some(attempts.len()),
                        point,
                    }
                }
            },
            RunError::Membrane { .. } => ErrorFacts::of(ErrorKind::Membrane),
            RunError::Crossed { point, .. } => ErrorFacts {
                point: Some(*point),
                ..ErrorFacts::of(ErrorKind::Membrane)
            },
            RunError::FinishedRunExists { .. } | RunError::ForeignRunDirectory { .. } => {
                ErrorFacts::of(ErrorKind::RunDirectory)
            }
            RunError::NoCheckpoint { .. }
            | RunError::CheckpointMismatch { .. }
            | RunError::BadCheckpoint { .. } => ErrorFacts::of(ErrorKind::BadCheckpoint),
        }
    }
}
