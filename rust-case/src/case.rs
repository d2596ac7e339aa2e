//! The validated case: every parameter of the paper with its derived quantities (DESIGN §3).
//!
//! A case file (TOML) is parsed into the raw structs of `case::file` (what the user typed),
//! then validated into [`Case`] (what the solvers use). All quantities are SI.
//!
//! Derived quantities:
//! - mean velocity `V̄ = Re·μ/(ρ·2Hs)` (or `Re` from a given `V̄`);
//! - surface shear modulus `G_s = μV̄/Ca_s`, Young's modulus `E = 2(1+ν)G_s/h` (or `Ca_s`
//!   from a given `E`);
//! - radius `a = ā·H0`, unstressed radius `a0 = a/(1+α)`;
//! - pre-stress `T0 = α·E/(1−ν²)` (Eq. 10), a stress; `T0·h` is the line tension;
//! - line stiffness `K = E·h/(1−ν²)`.

use crate::channel::Channel;
use serde::Serialize;
use std::path::PathBuf;

/// Fluid discretisation (velocity–pressure pair) on the quad mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Discretisation {
    /// Q2 velocity, linear discontinuous pressure defined on the reference cell (basix "DPC").
    Q2P1disc,
    /// Taylor–Hood Q2–Q1.
    Q2Q1,
    /// Equal order Q1–Q1 with PSPG/GLS stabilisation (FEniCSx only).
    Q1Q1Gls,
    /// Q3 velocity, Q2 pressure (FEniCSx only).
    Q3Q2,
}

/// How the viscous term is written (DESIGN §3): the gradient form `μ∇u:∇v` gives the
/// paper's outlet condition Eq. 13; the symmetric form `2μD(u):D(v)` gives zero traction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousForm {
    Gradient,
    Symmetric,
}

/// Which inertia terms are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inertia {
    /// Stokes flow each step (no `ρ∂u/∂t`, no convection).
    None,
    /// Unsteady Stokes: `ρ∂u/∂t`, no convection.
    Unsteady,
    /// Full Navier–Stokes.
    Full,
    /// Chosen from Re and the time scales (see `Case::resolved_inertia`).
    Auto,
}

/// Time discretisation of `∂u/∂t`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeScheme {
    Bdf1,
    Bdf2,
}

/// Initial state of the fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialFlow {
    /// The paper's: fluid at rest, inlet profile imposed from t = 0 (start-up transient).
    Rest,
    /// The steady single-phase flow at the case's Re.
    Steady,
}

/// Strong-coupling scheme for the membrane positions inside a step (DESIGN §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingScheme {
    /// One pass per step (explicit coupling).
    Explicit,
    /// Fixed point with constant under-relaxation.
    Constant,
    /// Fixed point with Aitken's dynamic relaxation.
    Aitken,
    /// Interface quasi-Newton with inverse Jacobian from a least-squares model.
    IqnIls,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct MeshSpec {
    /// Cells along x.
    pub nx: usize,
    /// Cells across the half channel.
    pub ny: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fluid {
    /// ρ (kg/m³).
    pub density: f64,
    /// μ (Pa·s).
    pub viscosity: f64,
    pub discretisation: Discretisation,
    pub viscous_form: ViscousForm,
    pub inertia: Inertia,
    pub time_scheme: TimeScheme,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Flow {
    /// `Re = ρ V̄ 2Hs / μ`.
    pub reynolds: f64,
    /// `V̄` (m/s), mean inlet velocity of Eq. 12.
    pub mean_velocity: f64,
    pub initial: InitialFlow,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Capsule {
    /// `ā = a/H0`.
    pub radius_ratio: f64,
    /// `a` (m), pre-inflated radius at t = 0.
    pub radius: f64,
    /// `a0 = a/(1+α)` (m), unstressed radius.
    pub unstressed_radius: f64,
    /// `Ca_s = μV̄/G_s`.
    pub capillary_number: f64,
    /// `G_s = E h / (2(1+ν))` (N/m).
    pub shear_modulus: f64,
    /// `E` (Pa).
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
    /// `h` (m).
    pub thickness: f64,
    /// `α = a/a0 − 1`.
    pub pre_inflation: f64,
    /// `T0 = α E/(1−ν²)` (Pa), Eq. 10. `T0·h` is the line tension (N/m).
    pub pre_stress: f64,
    /// `K = E h/(1−ν²)` (N/m).
    pub line_stiffness: f64,
    /// Lagrangian points on the simulated half membrane (both ends on the symmetry plane).
    pub points: usize,
    /// Initial centre, on the axis (m).
    pub centre_x: f64,
    /// Optional area-conserving correction of the positions after each step.
    pub area_correction: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Time {
    /// Time step (s).
    pub dt: f64,
    /// End time (s).
    pub end: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Coupling {
    pub scheme: CouplingScheme,
    /// Convergence when `‖r‖ ≤ tolerance·‖X^k − X^n‖` (relative to the step's displacement).
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Constant relaxation factor, and the first factor of Aitken and IQN-ILS.
    pub relaxation: f64,
    /// Past time steps whose secant pairs IQN-ILS reuses.
    pub reuse: usize,
    /// QR filter threshold of IQN-ILS.
    pub filter: f64,
    /// How many times a step that does not converge is retried with dt/2.
    pub max_retries: usize,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Output {
    /// Run directory.
    pub dir: PathBuf,
    /// Fluid fields every N steps (0: never).
    pub fields_every: usize,
    /// Membrane snapshots every N steps (0: never).
    pub snapshots_every: usize,
    /// Checkpoint every N steps (0: never).
    pub checkpoint_every: usize,
}

/// A validated case. A case without a capsule is a single-phase run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case {
    pub name: String,
    /// The file it was read from.
    pub source: PathBuf,
    pub channel: Channel,
    pub mesh: MeshSpec,
    pub fluid: Fluid,
    pub flow: Flow,
    pub capsule: Option<Capsule>,
    pub time: Time,
    pub coupling: Coupling,
    pub output: Output,
}
