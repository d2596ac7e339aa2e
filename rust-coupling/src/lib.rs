//! capsule-coupling: the one door to a fluid ([`fluid::FluidSolver`]) and the strong coupling
//! of the membrane and the fluid inside one time step (docs/ARCHITECTURE.md, "Strong coupling").
//!
//! The unknown of a step `tⁿ → tⁿ⁺¹ = tⁿ + dt` is the set of membrane positions `Xⁿ⁺¹`.
//! Backward Euler on the kinematic condition Eq. 11 (`∂X/∂t = u(X, t)`) gives the fixed-point
//! problem
//!
//! ```text
//! X = H(X) := Xⁿ + dt · uⁿ⁺¹[F(X)](X),
//! ```
//!
//! and BDF2, the scheme of the fluid's time derivative with `fluid.time_scheme = "bdf2"`
//! ([`Coupler::with_time_scheme`]), the same with the variable-step BDF2 coefficients
//! (`ω = dt/dt_prev`, `c₀ = (1+2ω)/(1+ω)`, `c₁ = 1+ω`, `c₂ = −ω²/(1+ω)`, the fluid's):
//!
//! ```text
//! X = H(X) := (c₁Xⁿ + c₂Xⁿ⁻¹)/c₀ + (dt/c₀) · uⁿ⁺¹[F(X)](X),
//! ```
//!
//! so that the coupled problem is second order in dt (BDF1 on the first step, as the fluid;
//! after a halved retry ω ≠ 1 keeps the order). The base `(c₁Xⁿ + c₂Xⁿ⁻¹)/c₀` and the
//! effective step `dt/c₀` go through [`Structure::advect`] like `Xⁿ` and `dt` do under BDF1.
//!
//! where `F(X)` are the nodal forces of Eq. 18 at the positions `X` and `uⁿ⁺¹[F](X)` is the
//! fluid velocity after one step from the committed state `uⁿ` with point forces `F`, sampled
//! at `X` with the same basis values that spread the forces. One coupling iteration evaluates
//! `X̃ᵏ = H(Xᵏ)` (forces → [`FluidSolver::solve_step`] → velocities → advection, ends kept on
//! the symmetry plane by [`Structure::advect`]; with `coupling.kink_correction = "local"` the
//! velocities first take module [`kink`]'s tangential self-mobility, so `uⁿ⁺¹[F](X)` above is
//! the sampled velocity plus `M_kink·F`) and its residual `rᵏ = X̃ᵏ − Xᵏ`; a scheme
//! proposes `Xᵏ⁺¹` (module [`relaxation`]: constant and Aitken; modules [`iqn_ils`] and
//! [`iqn_imvj`]).
//!
//! **Convergence** (`case.coupling.tolerance`, `tol`): the step is converged when
//!
//! ```text
//! ‖rᵏ‖ ≤ tol · max(‖X̃ᵏ − Xⁿ‖, 1e-10·‖Xⁿ‖),
//! ```
//!
//! Euclidean norms over all 2N coordinates. The residual is measured relative to the step's
//! own displacement, so the criterion does not depend on the units or on dt; the absolute
//! floor `1e-10·‖Xⁿ‖` (a million times above round-off of the positions) makes a step of a
//! capsule at rest in a fluid at rest converge instead of chasing round-off. The accepted
//! positions are `Xⁿ⁺¹ = X̃ᵏ`, the positions advected by the velocity the fluid commits.
//!
//! **Predictor**: `X⁰ = Xⁿ + dt·Uⁿ` with `Uⁿ` the velocities of the last accepted step (zero
//! on the first step). The **explicit** scheme is the classic explicit IB step: one pass at
//! `X⁰ = Xⁿ`, `Xⁿ⁺¹ = X̃⁰` (stable only for `dt ≲ (8/π)·μ·Δx/K`, docs/PHYSICS.md §6).
//!
//! **Reuse across steps** (IQN-ILS): the secant pairs of earlier steps are kept while the
//! effective step (`dt`, or `dt/c₀` under BDF2) stays the same (within [`SAME_DT`] relative:
//! steps aimed at the grid `k·dt` differ from dt by round-off) and dropped when it changes (a
//! halved retry, the shorter last step, the first BDF2 step after the BDF1 one).
//!
//! **Failures**: a step that does not converge in `max_iterations`, produces a non-finite
//! value, moves an iterate farther than half the capsule's extent from `Xⁿ`, or puts a point
//! outside the fluid domain is rewound and retried with `dt/2`, up to `max_retries` times;
//! then [`CouplingError::StepFailed`] names the step, t and the residual history of every
//! attempt. An accepted step that moves a point farther than half the capsule's extent is
//! [`CouplingError::Diverged`] (this is how an unstable explicit run stops, before any NaN).
//! With a domain set ([`Coupler::with_domain`]: the shared mesh), positions about to be
//! accepted are checked too: a point outside the fluid (below the symmetry plane, through
//! the wall or the outlet) fails the attempt, which is retried with dt/2, instead of being
//! committed and failing every retry of the next step.

pub mod fluid;
pub mod iqn_ils;
pub mod iqn_imvj;
pub mod kink;
pub mod relaxation;
pub mod state;

use crate::fluid::{FluidError, FluidSolver};
use capsule_case::case::{Coupling, CouplingScheme, Predictor, TimeScheme};
use nalgebra::{DVector, Vector2};

/// The membrane as the coupling sees it: forces on the fluid and the kinematic update.
pub trait Structure {
    /// Nodal forces on the fluid at positions `x` (N/m, Eq. 18).
    fn forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>>;
    /// `Xⁿ + dt·U` with the end nodes kept on the symmetry plane (Eqs. 11, 15).
    fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>>;
}

/// A proposer of the next iterate from the current one and its image `X̃ = H(X)`.
pub trait Accelerator {
    /// Forget the iterates of the current step (called before each attempt).
    fn begin_step(&mut self);
    /// `Xᵏ⁺¹` from `Xᵏ` and `X̃ᵏ = H(Xᵏ)`.
    fn propose(&mut self, x: &DVector<f64>, x_tilde: &DVector<f64>) -> DVector<f64>;
    /// The step was accepted: keep what may be reused by later steps.
    fn accept_step(&mut self);
    /// Forget everything learnt from earlier steps (their dt differs from the next one's).
    fn forget_history(&mut self);
    /// What it carries from one step to the next (for checkpoints; called between steps).
    fn state(&self) -> state::AcceleratorState;
    /// Take up a state saved by [`Accelerator::state`] of the same scheme.
    fn set_state(&mut self, state: &state::AcceleratorState) -> Result<(), String>;
}

/// The converged result of one step (not yet committed in the fluid).
#[derive(Clone, Debug)]
pub struct StepOutcome {
    /// `Xⁿ⁺¹ = X̃ᵏ`.
    pub positions: Vec<Vector2<f64>>,
    /// `Uᵏ`, the velocities of the solve the fluid commits.
    pub velocities: Vec<Vector2<f64>>,
    /// Inlet pressure of that solve (Pa).
    pub inlet_pressure: f64,
    /// Fluid solves in this attempt.
    pub iterations: usize,
    /// Final relative residual `‖rᵏ‖ / max(‖X̃ᵏ − Xⁿ‖, floor)`.
    pub residual: f64,
    /// Relative residual of every iteration.
    pub history: Vec<f64>,
}

/// Why an attempt at a step failed (a retry with dt/2 may cure it).
#[derive(Clone, Debug, PartialEq)]
pub enum AttemptFailure {
    NotConverged,
    NonFinite {
        what: &'static str,
        iteration: usize,
    },
    IterateDiverged {
        iteration: usize,
        distance: f64,
    },
    PointOutside {
        x: f64,
        y: f64,
        iteration: usize,
    },
}

impl std::fmt::Display for AttemptFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotConverged => write!(f, "not converged"),
            Self::NonFinite { what, iteration } => {
                write!(f, "non-finite {what} at iteration {iteration}")
            }
            Self::IterateDiverged {
                iteration,
                distance,
            } => write!(
                f,
                "iterate {iteration} moved a point {distance:.3e} m, more than half the capsule"
            ),
            Self::PointOutside { x, y, iteration } => write!(
                f,
                "iterate {iteration} put a point outside the fluid at ({x:.6e}, {y:.6e}) m"
            ),
        }
    }
}

/// One failed attempt: its dt, why, and the relative residuals it saw.
#[derive(Clone, Debug)]
pub struct FailedAttempt {
    pub dt: f64,
    pub failure: AttemptFailure,
    pub history: Vec<f64>,
}

fn describe_attempts(attempts: &[FailedAttempt]) -> String {
    attempts
        .iter()
        .map(|a| {
            let h: Vec<String> = a.history.iter().map(|r| format!("{r:.2e}")).collect();
            format!(
                "dt = {:.3e} s: {} (residuals [{}])",
                a.dt,
                a.failure,
                h.join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    // the cause is `source`, printed by the error chain: not repeated in the message
    #[error("fluid error in step {step} (t = {t:.6e} s)")]
    Fluid {
        step: usize,
        t: f64,
        #[source]
        source: FluidError,
    },
    #[error(
        "step {step} from t = {t:.6e} s failed after {} attempts: {}",
        attempts.len(),
        describe_attempts(attempts)
    )]
    StepFailed {
        step: usize,
        t: f64,
        attempts: Vec<FailedAttempt>,
    },
    #[error(
        "the coupling diverged in step {step} (t = {t:.6e} s, dt = {dt:.3e} s): a membrane \
         point moved {distance:.3e} m in one step, more than half the capsule's extent \
         ({limit:.3e} m){hint}"
    )]
    Diverged {
        step: usize,
        t: f64,
        dt: f64,
        distance: f64,
        limit: f64,
        hint: &'static str,
    },
    #[error("non-finite {what} in step {step} (t = {t:.6e} s)")]
    NonFinite {
        step: usize,
        t: f64,
        what: &'static str,
    },
}

/// An accepted step with what it cost.
#[derive(Clone, Debug)]
pub struct AdvanceReport {
    pub outcome: StepOutcome,
    /// The dt actually taken (`dt / 2^k` after k rejections).
    pub dt: f64,
    /// Attempts rejected before this one.
    pub rejected: Vec<FailedAttempt>,
}

/// Step sizes within this relative difference count as the same dt: the accelerator keeps
/// the secant pairs of earlier steps (they model the same coupling map).
pub const SAME_DT: f64 = 1e-9;

/// Floor of the displacement norm in the convergence test, relative to `‖Xⁿ‖`.
pub const DISPLACEMENT_FLOOR: f64 = 1e-10;

pub(crate) fn flatten(x: &[Vector2<f64>]) -> DVector<f64> {
    DVector::from_iterator(2 * x.len(), x.iter().flat_map(|p| [p.x, p.y]))
}

pub(crate) fn unflatten(v: &DVector<f64>) -> Vec<Vector2<f64>> {
    v.as_slice()
        .chunks_exact(2)
        .map(|c| Vector2::new(c[0], c[1]))
        .collect()
}

fn all_finite(x: &[Vector2<f64>]) -> bool {
    x.iter().all(|p| p.x.is_finite() && p.y.is_finite())
}

/// Half the larger side of the bounding box of `x`: the divergence limit of one step.
pub fn divergence_limit(x: &[Vector2<f64>]) -> f64 {
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for p in x {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    0.5 * (hi - lo).max()
}

fn max_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// The strong-coupling driver: one scheme, its memory, and the last accepted velocities.
pub struct Coupler {
    settings: Coupling,
    accelerator: Option<Box<dyn Accelerator>>,
    last_velocity: Option<Vec<Vector2<f64>>>,
    /// `Uⁿ⁻¹`, the accepted velocities of the step before the last.
    prior_velocity: Option<Vec<Vector2<f64>>>,
    /// The effective step of the last attempt (`dt`, or `dt/c₀` under BDF2).
    last_dt: Option<f64>,
    /// The fluid domain (the mesh both fluids use), for checking accepted positions.
    domain: Option<capsule_case::mesh::QuadMesh>,
    /// The kinematic update's time scheme.
    time_scheme: TimeScheme,
    /// `Xⁿ⁻¹` and the step `Xⁿ⁻¹ → Xⁿ` (BDF2), from the last accepted step.
    previous: Option<(Vec<Vector2<f64>>, f64)>,
    /// The membrane's tangential self-mobility added to the fluid's velocities (module
    /// [`kink`]; `coupling.kink_correction`).
    kink: Option<kink::KinkCorrection>,
}

/// The kinematic update of one attempt: `X̃ = base + dt_eff·U`.
struct Kinematic {
    base: Vec<Vector2<f64>>,
    dt_eff: f64,
}

impl Coupler {
    /// Check positions about to be accepted against this domain (see the module doc).
    pub fn with_domain(mut self, domain: capsule_case::mesh::QuadMesh) -> Self {
        self.domain = Some(domain);
        self
    }

    /// Add the membrane's tangential self-mobility to every velocity the fluid returns, before
    /// the kinematic update (module [`kink`]); the velocities reported are the corrected ones.
    pub fn with_kink_correction(mut self, kink: Option<kink::KinkCorrection>) -> Self {
        self.kink = kink;
        self
    }

    /// Advance the positions with this scheme (the fluid's `fluid.time_scheme`; BDF1 unless
    /// set).
    pub fn with_time_scheme(mut self, scheme: TimeScheme) -> Self {
        self.time_scheme = scheme;
        self
    }

    /// The velocities of the predictor `X⁰` of a step of size `dt` (`coupling.predictor`).
    fn predicted_velocity(&self, points: usize, dt: f64) -> Option<Vec<Vector2<f64>>> {
        let last = self.last_velocity.as_ref().filter(|u| u.len() == points)?;
        match (
            self.settings.predictor,
            &self.prior_velocity,
            &self.previous,
        ) {
            (Predictor::LinearVelocity, Some(prior), Some((_, dt_prev)))
                if prior.len() == points =>
            {
                let w = dt / dt_prev;
                Some(
                    last.iter()
                        .zip(prior)
                        .map(|(a, b)| a + (a - b) * w)
                        .collect(),
                )
            }
            _ => Some(last.clone()),
        }
    }

    /// The kinematic update of a step of size `dt` from `x_n` (see the module doc).
    fn kinematic(&self, x_n: &[Vector2<f64>], dt: f64) -> Kinematic {
        match (&self.previous, self.time_scheme) {
            (Some((x_prev, dt_prev)), TimeScheme::Bdf2) if x_prev.len() == x_n.len() => {
                let w = dt / dt_prev;
                let (c0, c1, c2) = ((1.0 + 2.0 * w) / (1.0 + w), 1.0 + w, -w * w / (1.0 + w));
                Kinematic {
                    base: x_n
                        .iter()
                        .zip(x_prev)
                        .map(|(a, b)| (a * c1 + b * c2) / c0)
                        .collect(),
                    dt_eff: dt / c0,
                }
            }
            _ => Kinematic {
                base: x_n.to_vec(),
                dt_eff: dt,
            },
        }
    }

    pub fn new(settings: Coupling) -> Self {
        let accelerator: Option<Box<dyn Accelerator>> = match settings.scheme {
            CouplingScheme::Explicit => None,
            CouplingScheme::Constant => {
                Some(Box::new(relaxation::Constant::new(settings.relaxation)))
            }
            CouplingScheme::Aitken => Some(Box::new(relaxation::Aitken::new(settings.relaxation))),
            CouplingScheme::IqnIls => Some(Box::new(iqn_ils::IqnIls::new(
                settings.relaxation,
                settings.reuse,
                settings.filter,
            ))),
            CouplingScheme::IqnImvj => Some(Box::new(iqn_imvj::IqnImvj::new(
                settings.relaxation,
                settings.filter,
            ))),
        };
        Coupler {
            settings,
            accelerator,
            last_velocity: None,
            prior_velocity: None,
            last_dt: None,
            domain: None,
            time_scheme: TimeScheme::Bdf1,
            previous: None,
            kink: None,
        }
    }

    pub fn settings(&self) -> &Coupling {
        &self.settings
    }

    /// Advance the membrane from `x_n` at time `t` (step number `step`, for messages) by `dt`,
    /// halving dt on failure up to `max_retries` times. On success the fluid has committed
    /// the step; the returned report says which dt was taken.
    pub fn advance(
        &mut self,
        fluid: &mut dyn FluidSolver,
        structure: &dyn Structure,
        x_n: &[Vector2<f64>],
        dt: f64,
        step: usize,
        t: f64,
    ) -> Result<AdvanceReport, CouplingError> {
        let fluid_err = |source| CouplingError::Fluid { step, t, source };
        let mut rejected = Vec::new();
        let mut dt_try = dt;
        loop {
            // Steps aimed at the grid `k·dt` differ from dt by round-off (1e-3 and
            // 1.0000000000000009e-3): the same step size, whose history stays valid.
            let kinematic = self.kinematic(x_n, dt_try);
            let dt_eff = kinematic.dt_eff;
            let same_dt = self
                .last_dt
                .is_some_and(|last| (last - dt_eff).abs() <= SAME_DT * dt_eff);
            if !same_dt {
                if let Some(acc) = self.accelerator.as_mut() {
                    acc.forget_history();
                }
                self.last_dt = Some(dt_eff);
            }
            let attempt = self
                .attempt(fluid, structure, x_n, dt_try, &kinematic)
                .map_err(fluid_err)?;
            match attempt {
                Ok(outcome) => {
                    let limit = divergence_limit(x_n);
                    let distance = max_distance(&outcome.positions, x_n);
                    if distance > limit {
                        let explicit = self.settings.scheme == CouplingScheme::Explicit;
                        return Err(CouplingError::Diverged {
                            step,
                            t,
                            dt: dt_try,
                            distance,
                            limit,
                            hint: if explicit {
                                "; the explicit scheme is unstable at this dt (docs/PHYSICS.md §6: \
                                 dt ≲ (8/π)·μ·Δx/K), use an implicit scheme or a smaller dt"
                            } else {
                                ""
                            },
                        });
                    }
                    fluid.commit().map_err(fluid_err)?;
                    if let Some(acc) = self.accelerator.as_mut() {
                        acc.accept_step();
                    }
                    self.prior_velocity = self.last_velocity.replace(outcome.velocities.clone());
                    self.previous = Some((x_n.to_vec(), dt_try));
                    return Ok(AdvanceReport {
                        outcome,
                        dt: dt_try,
                        rejected,
                    });
                }
                Err(failed) => {
                    fluid.rewind().map_err(fluid_err)?;
                    rejected.push(FailedAttempt {
                        dt: dt_try,
                        ..failed
                    });
                    if rejected.len() > self.settings.max_retries {
                        return Err(CouplingError::StepFailed {
                            step,
                            t,
                            attempts: rejected,
                        });
                    }
                    dt_try *= 0.5;
                }
            }
        }
    }

    /// One attempt at a step of size `dt`: iterate to convergence without committing.
    /// The outer `Err` is a fluid error (fatal); the inner one a failed attempt.
    fn attempt(
        &mut self,
        fluid: &mut dyn FluidSolver,
        structure: &dyn Structure,
        x_n: &[Vector2<f64>],
        dt: f64,
        kinematic: &Kinematic,
    ) -> Result<Result<StepOutcome, FailedAttempt>, FluidError> {
        let explicit = self.accelerator.is_none();
        let Kinematic { base, dt_eff } = kinematic;
        let mut x = match (self.predicted_velocity(x_n.len(), dt), explicit) {
            (Some(u), false) => structure.advect(base, &u, *dt_eff),
            _ => x_n.to_vec(),
        };
        if let Some(acc) = self.accelerator.as_mut() {
            acc.begin_step();
        }
        let floor = DISPLACEMENT_FLOOR * flatten(x_n).norm();
        let limit = divergence_limit(x_n);
        let max_iterations = if explicit {
            1
        } else {
            self.settings.max_iterations
        };
        let mut history = Vec::new();
        let fail = |failure, history: Vec<f64>| {
            Ok(Err(FailedAttempt {
                dt,
                failure,
                history,
            }))
        };
        for iteration in 1..=max_iterations {
            let forces = structure.forces(&x);
            if !all_finite(&forces) {
                let failure = AttemptFailure::NonFinite {
                    what: "membrane forces",
                    iteration,
                };
                return fail(failure, history);
            }
            let mut result = match fluid.solve_step(dt, &x, &forces) {
                Ok(r) => r,
                Err(FluidError::PointOutside { x, y }) => {
                    return fail(AttemptFailure::PointOutside { x, y, iteration }, history);
                }
                Err(e) => return Err(e),
            };
            if !all_finite(&result.velocities) || result.velocities.len() != x.len() {
                let failure = AttemptFailure::NonFinite {
                    what: "fluid velocities",
                    iteration,
                };
                return fail(failure, history);
            }
            if !result.inlet_pressure.is_finite() {
                let failure = AttemptFailure::NonFinite {
                    what: "inlet pressure",
                    iteration,
                };
                return fail(failure, history);
            }
            if let Some(kink) = &self.kink {
                kink.correct(&x, &forces, &mut result.velocities);
            }
            let x_tilde = structure.advect(base, &result.velocities, *dt_eff);
            let (xv, xtv) = (flatten(&x), flatten(&x_tilde));
            let displacement = (&xtv - flatten(x_n)).norm();
            let residual = (&xtv - &xv).norm() / displacement.max(floor);
            history.push(residual);
            if !residual.is_finite() {
                let failure = AttemptFailure::NonFinite {
                    what: "residual",
                    iteration,
                };
                return fail(failure, history);
            }
            if explicit || residual <= self.settings.tolerance {
                let outside = self
                    .domain
                    .as_ref()
                    .and_then(|mesh| x_tilde.iter().find(|p| mesh.locate(p.x, p.y).is_none()));
                if let Some(p) = outside {
                    let (x, y) = (p.x, p.y);
                    return fail(AttemptFailure::PointOutside { x, y, iteration }, history);
                }
                return Ok(Ok(StepOutcome {
                    positions: x_tilde,
                    velocities: result.velocities,
                    inlet_pressure: result.inlet_pressure,
                    iterations: iteration,
                    residual,
                    history,
                }));
            }
            if iteration == max_iterations {
                break;
            }
            let acc = self.accelerator.as_mut().expect("implicit scheme");
            let next = unflatten(&acc.propose(&xv, &xtv));
            if !all_finite(&next) {
                let failure = AttemptFailure::NonFinite {
                    what: "iterate",
                    iteration,
                };
                return fail(failure, history);
            }
            let distance = max_distance(&next, x_n);
            if distance > limit {
                return fail(
                    AttemptFailure::IterateDiverged {
                        iteration,
                        distance,
                    },
                    history,
                );
            }
            x = next;
        }
        fail(AttemptFailure::NotConverged, history)
    }
}

impl Structure for capsule_membrane::Membrane {
    fn forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        self.nodal_forces(x)
    }

    fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        capsule_membrane::Membrane::advect(self, x_n, u, dt)
    }
}

impl Structure for capsule_membrane::MembraneSet {
    fn forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        self.nodal_forces(x)
    }

    fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        capsule_membrane::MembraneSet::advect(self, x_n, u, dt)
    }
}
