//! The validated case: every parameter of the paper with its derived quantities (docs/PHYSICS.md §2).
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
use crate::mesh::QuadMesh;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub mod capsules;
mod clearance;
mod contact;
mod display;
mod domain;
mod error;
pub mod file;
pub mod limits;
pub mod resolved;
mod validate;
mod wall_file;

pub use clearance::distance_to_wall;
pub use contact::{Contact, ContactModel};
pub use display::{approx, show, significant};
pub use error::{CaseError, CaseErrorKind};
pub use validate::PAPER_CHANNEL;
pub use wall_file::MAX_ROWS as WALL_FILE_MAX_ROWS;

/// Fluid discretisation (velocity–pressure pair) on the quad mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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

impl Discretisation {
    /// The name as the case file spells it.
    pub fn name(self) -> &'static str {
        match self {
            Discretisation::Q2P1disc => "q2-p1disc",
            Discretisation::Q2Q1 => "q2-q1",
            Discretisation::Q1Q1Gls => "q1-q1-gls",
            Discretisation::Q3Q2 => "q3-q2",
        }
    }
}

/// How the viscous term is written (docs/PHYSICS.md §4): the gradient form `μ∇u:∇v` gives the
/// paper's outlet condition Eq. 13; the symmetric form `2μD(u):D(v)` gives zero traction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousForm {
    Gradient,
    Symmetric,
}

/// Which inertia terms are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inertia {
    /// Stokes flow each step (no `ρ∂u/∂t`, no convection).
    None,
    /// Unsteady Stokes: `ρ∂u/∂t`, no convection.
    Unsteady,
    /// Full Navier–Stokes.
    Full,
    /// Chosen from Re and the time scales (see [`Case::resolved_inertia`]).
    Auto,
}

/// Time discretisation of `∂u/∂t`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeScheme {
    Bdf1,
    Bdf2,
}

/// Initial state of the fluid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialFlow {
    /// The paper's: fluid at rest, inlet profile imposed from t = 0 (start-up transient).
    Rest,
    /// The steady single-phase flow at the case's Re.
    Steady,
}

/// The membrane's tension law (`capsule.law`; docs/PHYSICS.md §3): line versions (plane
/// strain, no stretch along the depth) of the 2-D laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MembraneLaw {
    /// The paper's, Eqs. 8–10: `T = E/(1−ν²)(λ − 1)`.
    Hookean,
    /// `T = (G_s/h)(λ − λ⁻³)`.
    NeoHookean,
    /// `T = (G_s/h)(1+C) λ(λ² − 1)`, `C = capsule.skalak_c`.
    Skalak,
}

impl MembraneLaw {
    /// The name as the case file spells it.
    pub fn name(self) -> &'static str {
        match self {
            MembraneLaw::Hookean => "hookean",
            MembraneLaw::NeoHookean => "neo-hookean",
            MembraneLaw::Skalak => "skalak",
        }
    }

    /// The tension `T(λ)` (Pa) of the law with `G = G_s/h`, `S = E/(1−ν²)` and Skalak's `C`;
    /// the membrane crate's `capsule_membrane::law` is the implementation, this is what
    /// `capsule check` needs before any membrane exists.
    pub fn tension(self, stretch: f64, g: f64, s: f64, c: f64) -> f64 {
        match self {
            MembraneLaw::Hookean => s * (stretch - 1.0),
            MembraneLaw::NeoHookean => g * (stretch - stretch.powi(-3)),
            MembraneLaw::Skalak => g * (1.0 + c) * stretch * (stretch - 1.0) * (stretch + 1.0),
        }
    }

    /// `dT/dλ` (Pa), as [`MembraneLaw::tension`].
    pub fn tension_slope(self, stretch: f64, g: f64, s: f64, c: f64) -> f64 {
        match self {
            MembraneLaw::Hookean => s,
            MembraneLaw::NeoHookean => g * (1.0 + 3.0 * stretch.powi(-4)),
            MembraneLaw::Skalak => g * (1.0 + c) * (3.0 * stretch * stretch - 1.0),
        }
    }
}

/// Strong-coupling scheme for the membrane positions inside a step (docs/PHYSICS.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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
    /// Interface quasi-Newton with a multi-vector inverse Jacobian kept from step to step.
    IqnImvj,
}

/// How the membrane nodes take their velocity from the fluid (docs/ARCHITECTURE.md,
/// "Membrane velocity and force spreading").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// The fluid's velocity basis at the node (Eq. 18's test functions): continuous, not
    /// divergence-free pointwise; the capsule loses area at first order in h.
    Basis,
    /// The curl of a C¹ spline of the discrete stream function: divergence-free pointwise.
    StreamFunction,
}

/// The spline through the stream function's nodal values (`coupling.stream_spline`, with
/// `sampling = "stream-function"`; docs/ARCHITECTURE.md, "Membrane velocity and force spreading").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StreamSpline {
    /// The bicubic spline through the nodal values: its kernel changes shape with a point's
    /// position in its cell, and the membrane velocity's error with it.
    Interpolating,
    /// The quasi-interpolating cubic B-spline: the same kernel everywhere, exact for cubics,
    /// C² (docs/STUDIES.md §3, "The smoothing spline, landed").
    QuasiInterpolating,
}

impl StreamSpline {
    pub fn name(self) -> &'static str {
        match self {
            StreamSpline::Interpolating => "interpolating",
            StreamSpline::QuasiInterpolating => "quasi-interpolating",
        }
    }

    /// The spline the case file calls `name`, if any (for tools that take it as an option).
    pub fn from_name(name: &str) -> Option<Self> {
        [
            StreamSpline::Interpolating,
            StreamSpline::QuasiInterpolating,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

/// The first iterate of a coupled step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// `X⁰` advected with the last accepted velocities `Uⁿ` (for BDF1: `2Xⁿ − Xⁿ⁻¹`).
    ConstantVelocity,
    /// `X⁰` advected with the velocities extrapolated linearly to `tⁿ⁺¹` from `Uⁿ` and
    /// `Uⁿ⁻¹` (for BDF1 at constant dt: `3Xⁿ − 3Xⁿ⁻¹ + Xⁿ⁻²`).
    LinearVelocity,
}

impl Predictor {
    pub fn name(self) -> &'static str {
        match self {
            Predictor::ConstantVelocity => "constant-velocity",
            Predictor::LinearVelocity => "linear-velocity",
        }
    }
}

/// How the membrane forces enter the fluid's momentum equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spreading {
    /// The transpose of the sampling, so that `Σ F·U = b·u` (the power balance that keeps
    /// implicit IB stable); with `sampling = "basis"` the same as `basis`.
    Adjoint,
    /// Through the velocity basis at the nodes (Eq. 18), whatever the sampling.
    Basis,
}

/// A correction of the membrane velocity for the kink of the tangential load
/// (capsule-coupling's `kink` module; docs/STUDIES.md §3, "A local correction of the kink").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KinkCorrection {
    /// The sampled velocity as it is: first order in h under a tangential load.
    None,
    /// The local tangential self-mobility `c·h_n·f_τ/μ` added along the membrane (calibrated
    /// for the stream-function sampling with adjoint spreading).
    Local,
    /// The tangential load carried into the Rust fluid as a smooth body force whose velocity
    /// has the kink, in the membrane's own frame (capsule-fluid's `transfer::kink_field`,
    /// docs/STUDIES.md §3, "The kink in the transfer: the membrane's frame"): one capsule on
    /// the axis of the half channel, quasi-steady Stokes, the Rust fluid only.
    Field,
}

impl KinkCorrection {
    pub fn name(self) -> &'static str {
        match self {
            KinkCorrection::None => "none",
            KinkCorrection::Local => "local",
            KinkCorrection::Field => "field",
        }
    }
}

impl Sampling {
    pub fn name(self) -> &'static str {
        match self {
            Sampling::Basis => "basis",
            Sampling::StreamFunction => "stream-function",
        }
    }
}

impl Spreading {
    pub fn name(self) -> &'static str {
        match self {
            Spreading::Adjoint => "adjoint",
            Spreading::Basis => "basis",
        }
    }
}

impl CouplingScheme {
    /// The name as the case file spells it.
    pub fn name(self) -> &'static str {
        match self {
            CouplingScheme::Explicit => "explicit",
            CouplingScheme::Constant => "constant",
            CouplingScheme::Aitken => "aitken",
            CouplingScheme::IqnIls => "iqn-ils",
            CouplingScheme::IqnImvj => "iqn-imvj",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct MeshSpec {
    /// Cells along x.
    pub nx: usize,
    /// Cells between the axis and the wall (the full channel has `2·ny` rows).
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
    /// `T0 = α E/(1−ν²)` (Pa), Eq. 10, for the Hookean law; the law's `T(1+α)` for the
    /// others (the initial stretch is `1+α` for every law). `T0·h` is the line tension (N/m).
    pub pre_stress: f64,
    /// `K = E h/(1−ν²)` (N/m).
    pub line_stiffness: f64,
    /// Lagrangian points on the half membrane (both ends on the symmetry plane) of the half
    /// channel; in the full channel the closed ring keeps their spacing and has
    /// `2(points − 1)` nodes (`capsule_membrane::FullRing`, "Points").
    pub points: usize,
    /// Initial centre (m): `centre_x` along the axis ...
    pub centre_x: f64,
    /// ... and `centre_y` across it: 0 on the axis (a half ring in the half domain); another
    /// value needs the full channel (a closed ring; `channel.domain = "auto"` picks it).
    pub centre_y: f64,
    /// Optional area-conserving correction of the positions after each step.
    pub area_correction: bool,
    /// The tension law (default Hookean, the paper's).
    pub law: MembraneLaw,
    /// Skalak's `C` (used by `law = "skalak"` only; default 1), `> −1/2`.
    pub skalak_c: f64,
    /// Bending modulus `κ` (N·m), `≥ 0` (default 0: no bending energy).
    pub bending_modulus: f64,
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
    /// The membrane velocity from the fluid.
    pub sampling: Sampling,
    /// The stream function's spline (used with `sampling = StreamFunction` only).
    pub stream_spline: StreamSpline,
    /// The membrane forces into the fluid.
    pub spreading: Spreading,
    /// The correction of the membrane velocity for the tangential load's kink.
    pub kink_correction: KinkCorrection,
    /// The first iterate of a step.
    pub predictor: Predictor,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Output {
    /// Run directory.
    pub dir: PathBuf,
    /// Fluid fields every N steps (0: never).
    pub fields_every: usize,
    /// Fluid fields (and a membrane snapshot) also at the first step at or after each of
    /// these times (s), sorted: the instants a figure shows.
    pub fields_at: Vec<f64>,
    /// Membrane snapshots every N steps (0: never).
    pub snapshots_every: usize,
    /// Checkpoint every N steps (0: never).
    pub checkpoint_every: usize,
}

/// A validated case. A case without a capsule is a single-phase run; with several, each is
/// its own membrane (a half ring on the axis in the half channel, a closed ring anywhere in the
/// full one), kept apart by the contact model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case {
    pub name: String,
    /// The file it was read from.
    pub source: PathBuf,
    pub channel: Channel,
    pub mesh: MeshSpec,
    pub fluid: Fluid,
    pub flow: Flow,
    /// The capsules, in the order of the case file (`[capsule]` is one, `[[capsule]]` any
    /// number); empty for a single-phase case.
    pub capsules: Vec<Capsule>,
    /// The repulsion between membranes and the wall; `Some` exactly when there is a capsule.
    pub contact: Option<Contact>,
    pub time: Time,
    pub coupling: Coupling,
    pub output: Output,
}

/// `inertia = "auto"` keeps convection above this Reynolds number.
pub const AUTO_FULL_REYNOLDS: f64 = 1.0;
/// `inertia = "auto"` keeps `ρ∂u/∂t` when the viscous time is at least this fraction of the
/// run ...
pub const AUTO_UNSTEADY_RUN_FRACTION: f64 = 0.01;
/// ... or at least this fraction of the membrane relaxation time `μa/G_s`.
pub const AUTO_UNSTEADY_MEMBRANE_FRACTION: f64 = 0.1;

impl Case {
    /// Read and validate a case file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Case, CaseError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| CaseError::read(path, e))?;
        Case::from_str(&text, path)
    }

    /// Parse and validate the text of a case file; `path` names it in messages and gives the
    /// default name (its stem).
    pub fn from_str(text: &str, path: impl AsRef<Path>) -> Result<Case, CaseError> {
        let path = path.as_ref();
        let raw: file::CaseFile =
            toml::from_str(text).map_err(|e| CaseError::from_toml(path, text, &e))?;
        validate::validate(raw, path, text)
    }

    /// The structured quad mesh of the case's resolved domain (docs/ARCHITECTURE.md, "The
    /// mesh"; [`Case::resolved_domain`]).
    pub fn quad_mesh(&self) -> QuadMesh {
        let channel = self.channel.clone().with_domain(self.resolved_domain().0);
        QuadMesh::channel(&channel, &self.mesh)
    }

    /// Viscous diffusion time across the half channel, `ρHs²/μ` (s); 0.25 s in the seed.
    pub fn viscous_time(&self) -> f64 {
        self.fluid.density * self.channel.hs * self.channel.hs / self.fluid.viscosity
    }

    /// Transit time of the mean flow through the channel, `L/V̄` (s); 4.5 s in the seed.
    pub fn transit_time(&self) -> f64 {
        self.channel.length / self.flow.mean_velocity
    }

    /// Membrane relaxation time `μa/G_s` (s), if there is a capsule (the longest of the
    /// capsules' when there are several); ≈ 0.02 s in the seed.
    pub fn membrane_time(&self) -> Option<f64> {
        self.capsules
            .iter()
            .map(|c| self.fluid.viscosity * c.radius / c.shear_modulus)
            .reduce(f64::max)
    }

    /// The inertia the fluid solvers use, and why.
    ///
    /// Anything but `"auto"` is used as written. For `inertia = "auto"`:
    /// 1. **`Full`** (Navier–Stokes) if `Re > 1` ([`AUTO_FULL_REYNOLDS`]): `Re = ρV̄·2Hs/μ`
    ///    is the ratio of convective to viscous momentum transport, so above 1 convection is
    ///    no longer a small correction. Below it, it is: at Re = 1 in the seed channel it
    ///    changed the single-phase inlet pressure by 2e-5 relative (docs/PHYSICS.md §6).
    /// 2. else **`Unsteady`** (Stokes with `ρ∂u/∂t`) if the viscous diffusion time
    ///    `t_ν = ρHs²/μ` is at least 1 % of the run length `time.end`
    ///    ([`AUTO_UNSTEADY_RUN_FRACTION`]) — the start-up from rest and any change of the
    ///    flow then take a visible part of the run — or, with a capsule, at least 10 % of the
    ///    membrane relaxation time `μa/G_s` ([`AUTO_UNSTEADY_MEMBRANE_FRACTION`]) — the fluid
    ///    then does not follow the membrane instantly. Seed: `t_ν` = 0.25 s against a 2 s run
    ///    and a 0.02 s membrane time: unsteady.
    /// 3. else **`None`**: the flow is quasi-steady on every time scale of the run (Stokes
    ///    each step).
    pub fn resolved_inertia(&self) -> (Inertia, String) {
        if self.fluid.inertia != Inertia::Auto {
            return (self.fluid.inertia, "as set in the case file".to_string());
        }
        let re = self.flow.reynolds;
        if re > AUTO_FULL_REYNOLDS {
            return (
                Inertia::Full,
                format!(
                    "auto: Re = {re} > {AUTO_FULL_REYNOLDS}, convection is not a small \
                     correction: full Navier–Stokes"
                ),
            );
        }
        let tv = self.viscous_time();
        let run = self.time.end;
        let membrane = self.membrane_time();
        let by_run = tv >= AUTO_UNSTEADY_RUN_FRACTION * run;
        let by_membrane = membrane.is_some_and(|tm| tv >= AUTO_UNSTEADY_MEMBRANE_FRACTION * tm);
        let membrane_text = membrane
            .map(|tm| format!(" and the membrane time μa/G_s = {tm:.3e} s"))
            .unwrap_or_default();
        let times =
            format!("viscous time ρHs²/μ = {tv:.3e} s against the run ({run} s){membrane_text}");
        if by_run || by_membrane {
            (
                Inertia::Unsteady,
                format!(
                    "auto: Re = {re} ≤ {AUTO_FULL_REYNOLDS} (convection negligible); {times}: \
                     the flow is not quasi-steady (t_ν ≥ {}·end or ≥ {}·μa/G_s), unsteady Stokes",
                    AUTO_UNSTEADY_RUN_FRACTION, AUTO_UNSTEADY_MEMBRANE_FRACTION
                ),
            )
        } else {
            (
                Inertia::None,
                format!(
                    "auto: Re = {re} ≤ {AUTO_FULL_REYNOLDS} (convection negligible); {times}: \
                     quasi-steady, Stokes each step"
                ),
            )
        }
    }

    /// The explicit-membrane stability estimate `dt ≲ (8/π)·μ·Δx/K` (docs/PHYSICS.md §6) for the
    /// smallest and the largest cell size of [`QuadMesh::cell_size_range`], in s:
    /// about 3–7e-4 s on the paper mesh. The strongly coupled scheme does not need it; it is
    /// the step an explicit coupling could take. `(∞, ∞)` for a single-phase case; with
    /// several capsules the smallest of theirs ([`Case::capsule_stability_dt`]).
    ///
    /// `K` is the law's tangent line modulus at the initial stretch, [`Capsule::tangent_line_stiffness`]
    /// (the Hookean `E h/(1−ν²)` for the paper's law). With a bending modulus κ the mode of
    /// wavenumber `k = π/Δx` relaxes at the rate `(K k + κ k³)/(4μ)` and the estimate is
    /// `dt ≲ 8μ/(K k + κ k³)` (docs/PHYSICS.md §6).
    pub fn explicit_stability_dt(&self) -> (f64, f64) {
        self.capsules
            .iter()
            .map(|c| self.capsule_stability_dt(c))
            .fold((f64::INFINITY, f64::INFINITY), |(a, b), (c, d)| {
                (a.min(c), b.min(d))
            })
    }

    /// [`Case::explicit_stability_dt`] of one capsule.
    pub fn capsule_stability_dt(&self, capsule: &Capsule) -> (f64, f64) {
        let (dx_min, dx_max) = self.quad_mesh().cell_size_range();
        let mu = self.fluid.viscosity;
        let k_line = capsule.tangent_line_stiffness();
        if capsule.bending_modulus == 0.0 {
            let scale = 8.0 / std::f64::consts::PI * mu / k_line;
            return (scale * dx_min, scale * dx_max);
        }
        let dt = |dx: f64| {
            let k = std::f64::consts::PI / dx;
            8.0 * mu / (k_line * k + capsule.bending_modulus * k * k * k)
        };
        (dt(dx_min), dt(dx_max))
    }
}

impl Capsule {
    /// The law's tangent line modulus at the initial stretch, `h·dT/dλ(1+α)` (N/m): the
    /// Hookean `K = E h/(1−ν²)` for `law = "hookean"`, `G_s(1 + 3(1+α)⁻⁴)` for neo-Hooke,
    /// `G_s(1+C)(3(1+α)² − 1)` for Skalak.
    pub fn tangent_line_stiffness(&self) -> f64 {
        match self.law {
            MembraneLaw::Hookean => self.line_stiffness,
            law => {
                let s = self.youngs_modulus / (1.0 - self.poisson_ratio * self.poisson_ratio);
                let g = self.shear_modulus / self.thickness;
                law.tension_slope(1.0 + self.pre_inflation, g, s, self.skalak_c) * self.thickness
            }
        }
    }

    /// The law's small-strain line modulus `h·dT/dλ(1)` (N/m): `K` for Hooke, `4G_s` for
    /// neo-Hooke, `2G_s(1+C)` for Skalak (docs/PHYSICS.md §3).
    pub fn small_strain_line_stiffness(&self) -> f64 {
        match self.law {
            MembraneLaw::Hookean => self.line_stiffness,
            law => {
                let g = self.shear_modulus / self.thickness;
                law.tension_slope(1.0, g, 0.0, self.skalak_c) * self.thickness
            }
        }
    }

    /// Pre-stress line tension `T0·h` (N/m).
    pub fn pre_tension(&self) -> f64 {
        self.pre_stress * self.thickness
    }

    /// Laplace pressure jump of the pre-stressed circle at rest, `T0·h/a` (Pa); 0.018985 Pa
    /// for Fig. 3.
    pub fn laplace_pressure(&self) -> f64 {
        self.pre_tension() / self.radius
    }
}
