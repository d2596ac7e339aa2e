//! The pure-Rust FEM fluid solver of capsule-ib: the incompressible (Navier–)Stokes equations
//! (Eqs. 2, 3) in the half channel with the boundary conditions of Eqs. 12–14, discretised
//! with Q2–P1disc or Taylor–Hood Q2–Q1 on the structured mapped quad mesh shared with the
//! FEniCSx solver (docs/ARCHITECTURE.md, "Discretisation details"), with the membrane forces
//! as point sources and the velocities sampled with the same basis (Eqs. 16–18).
//!
//! Layout, in the order of the math:
//! - [`quadrature`]: 4×4 Gauss–Legendre per cell, 4 points per facet;
//! - [`space`]: the Q2 / Q1 / P1disc spaces, their numbering and the bilinear geometry;
//! - [`assembly`]: the weak form (derived there) and its matrices and vectors;
//! - [`boundary`]: the Dirichlet data of Eqs. 12–14, found topologically;
//! - [`sparse`], [`ordering`], [`linear`]: the CSC matrix, a stable saddle-point elimination
//!   order, and the faer `LDLᵀ` / LU solvers;
//! - [`points`]: point sources and velocity sampling through the Q2 basis;
//! - [`stream`], [`transfer`]: the divergence-free membrane velocity from a C¹ stream
//!   function, its adjoint spreading, and the choice between the two pairs;
//! - [`solver`]: the time stepper [`ChannelFlow`] (BDF1/BDF2, steady Stokes/Navier–Stokes);
//! - [`norms`]: L2 errors against exact fields (verification);
//! - [`vtu`]: ParaView output.
//!
//! Everything public is SI; internally lengths are scaled by `Hs` and the pressure unknown is
//! `p ℓ/μ` (see [`assembly`]).

// Element loops index several parallel arrays (basis values, gradients, local matrices) by
// the same local index; explicit ranges read closer to the formulas than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod assembly;
pub mod boundary;
pub mod linear;
pub mod norms;
pub mod ordering;
pub mod points;
pub mod quadrature;
pub mod single_layer;
pub mod solver;
pub mod space;
pub mod sparse;
pub mod stream;
pub mod transfer;
pub mod vtu;

pub use solver::{ChannelFlow, Checkpoint, FluidSettings, NewtonSettings, StepOutput};
pub use space::PressureSpace;

/// Errors of the fluid solver. Each names what was wrong and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum FluidError {
    #[error("point {index} at ({x:.6e}, {y:.6e}) m lies outside the fluid domain")]
    PointOutside { index: usize, x: f64, y: f64 },
    #[error("{0} points but {1} forces: one force per point is expected")]
    LengthMismatch(usize, usize),
    #[error(
        "the discretisation {0} is not available in the Rust fluid solver \
         (expected q2-p1disc or q2-q1)"
    )]
    Unsupported(String),
    #[error("invalid fluid setting {key} = {value}: expected {expected}")]
    InvalidSetting {
        key: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("sparse factorisation failed: {0}")]
    Factorisation(String),
    #[error("linear solve failed: relative residual {residual:.3e} above {tolerance:.1e}")]
    Residual { residual: f64, tolerance: f64 },
    #[error(
        "Newton's method did not converge in {iterations} iterations \
         (last relative update {update:.3e}, tolerance {tolerance:.1e})"
    )]
    Newton {
        iterations: usize,
        update: f64,
        tolerance: f64,
    },
    #[error("no trial step to {0}: call trial_step first")]
    NoTrial(&'static str),
    #[error("checkpoint does not fit this solver: {0}")]
    Checkpoint(String),
    #[error("cannot write {path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}
