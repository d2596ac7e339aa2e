//! The fluid solver object: the discretised channel, its constrained operators (factorised
//! once per time-step size and cached) and the committed / trial states.
//!
//! Steady problems: Stokes (`inertia = none | unsteady`) or Navier–Stokes (`full`, Newton's
//! method from the Stokes solution, LU with its symbolic part reused). Time stepping
//! ([`step`]): BDF1 or BDF2 (BDF1 on the first step) for `ρ∂u/∂t`. Without convection the
//! matrix is symmetric, factorised (`LDLᵀ`) once per dt and cached. With `inertia = full` the
//! convection is semi-implicit, `ρ((w·∇)u, v)` with `w` extrapolated from the committed
//! steps exactly as the FEniCSx solver does (`fenicsx_fluid/solver.py`): the matrix changes
//! every step, is factorised (LU, symbolic part reused) once per step and kept for all the
//! coupling iterations of that step; each coupling iteration is one back-solve.

pub mod sharp;
pub mod step;

use crate::assembly::{Assembler, Constraints, Convection, OperatorSpec};
use crate::boundary::{channel_constraints, exact_constraints};
use crate::linear::{Factorised, Symbolic};
use crate::points::PointSet;
use crate::space::{DofMap, Geometry, PressureSpace};
use crate::sparse::CscMatrix;
use crate::transfer::Transfer;
use crate::FluidError;
use capsule_case::case::{Inertia, Sampling, Spreading, StreamSpline, TimeScheme, ViscousForm};
use capsule_case::mesh::{FacetMarker, QuadMesh};
use serde::{Deserialize, Serialize};

pub use step::{Checkpoint, StepOutput};

/// Newton's method for steady Navier–Stokes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    pub max_iterations: usize,
    /// On the relative update `‖uᵏ⁺¹ − uᵏ‖∞/‖uᵏ⁺¹‖∞` of the velocity.
    pub tolerance: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iterations: 30,
            tolerance: 1e-11,
        }
    }
}

/// Physical and numerical settings of the fluid (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidSettings {
    /// ρ (kg/m³).
    pub density: f64,
    /// μ (Pa·s).
    pub viscosity: f64,
    pub pressure: PressureSpace,
    pub viscous_form: ViscousForm,
    /// `None`, `Unsteady` or `Full` (`Auto` must be resolved by the caller).
    pub inertia: Inertia,
    pub time_scheme: TimeScheme,
    /// `V̄` (m/s) of the inflow, Eq. 12.
    pub mean_velocity: f64,
    pub newton: NewtonSettings,
    /// The membrane velocity from the fluid (`coupling.sampling`).
    pub sampling: Sampling,
    /// The stream function's spline (`coupling.stream_spline`; with `Sampling::StreamFunction`).
    pub stream_spline: StreamSpline,
    /// The membrane forces into the fluid (`coupling.spreading`).
    pub spreading: Spreading,
}

impl FluidSettings {
    fn validate(&self) -> Result<(), FluidError> {
        let positive = |key: &'static str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(FluidError::InvalidSetting {
                    key,
                    value: format!("{v}"),
                    expected: "a positive finite number",
                })
            }
        };
        positive("fluid.density", self.density)?;
        positive("fluid.viscosity", self.viscosity)?;
        if !(self.mean_velocity >= 0.0 && self.mean_velocity.is_finite()) {
            return Err(FluidError::InvalidSetting {
                key: "flow.mean_velocity",
                value: format!("{}", self.mean_velocity),
                expected: "a finite number ≥ 0",
            });
        }
        if self.inertia == Inertia::Auto {
            return Err(FluidError::InvalidSetting {
                key: "fluid.inertia",
                value: "auto".into(),
                expected: "none, unsteady or full (resolve auto before building the solver)",
            });
        }
        Ok(())
    }
}

/// Cached factorisations are keyed by their mass coefficient (0 for steady Stokes).
const CACHE_SIZE: usize = 4;

/// The committed fluid state (full unknown vectors, scaled).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub u: Vec<f64>,
    pub u_prev: Option<Vec<f64>>,
    /// The step size that led from `u_prev` to `u` (for variable-step BDF2).
    pub last_dt: f64,
    pub steps: usize,
    pub time: f64,
}

/// The load vector of the point forces, their located points, and the forces actually
/// spread (the nodal forces, or their normal parts under the kink field).
pub(crate) type PointLoad<'a> = (Vec<f64>, PointSet, std::borrow::Cow<'a, [[f64; 2]]>);

/// The Rust FEM solver of the channel flow.
pub struct ChannelFlow {
    pub mesh: QuadMesh,
    pub settings: FluidSettings,
    /// Length scale ℓ = Hs (m).
    pub scale: f64,
    pub assembler: Assembler,
    pub constraints: Constraints,
    /// Q2 node positions (m).
    pub positions: Vec<[f64; 2]>,
    /// Sampling of the membrane velocity and spreading of its forces.
    pub transfer: Transfer,
    /// The pressure correction of the adjoint stream-function spreading (built on first use).
    gauge: Option<crate::transfer::gauge::PressureGauge>,
    mass: CscMatrix,
    signs: Vec<i8>,
    pattern_symmetric: Option<(CscMatrix, Symbolic)>,
    pattern_coupled: Option<(CscMatrix, Symbolic)>,
    cache: Vec<(u64, Factorised, Vec<f64>)>,
    /// Pattern and symbolic LU of the semi-implicit (Oseen) step operator.
    pub(crate) pattern_oseen: Option<(CscMatrix, Symbolic)>,
    /// The factorised semi-implicit operator of the current step, keyed by (dt bits,
    /// generation of the committed state).
    pub(crate) step_operator: Option<((u64, u64), Factorised, Vec<f64>)>,
    /// Bumped whenever the committed state changes (commit, restore, initial states).
    pub(crate) generation: u64,
    /// Numeric factorisations done so far (diagnostics).
    pub(crate) factorisations: usize,
    /// Fixed loads (body force, outlet traction), scaled.
    fixed_load: Vec<f64>,
    pub(crate) committed: State,
    pub(crate) trial: Option<Vec<f64>>,
    pub(crate) trial_dt: f64,
    /// The last trial's gauge load (`gauge_load`), applied to its pressure at commit.
    pub(crate) trial_gauge: Option<Vec<f64>>,
    /// `(ρ/Δt)·M·h` of the committed history, keyed by `(Δt, generation)` like
    /// `step_operator`: the same for every trial of a step.
    pub(crate) history_load: Option<((u64, u64), Vec<f64>)>,
    /// The steady single-phase solution once computed.
    steady: Option<Vec<f64>>,
    /// The tangential load through the kink field (`transfer::kink_field`) instead of point
    /// forces. A study option of the fixed-membrane examples, not a case key: coupled runs
    /// with it are not right yet (docs/STUDIES.md §3, "The kink in the transfer: a first
    /// prototype").
    pub kink_transfer: Option<crate::transfer::kink_field::KinkSettings>,
}

impl ChannelFlow {
    /// Discretise `mesh` with the settings and the channel boundary conditions (Eqs. 12–14).
    pub fn new(mesh: &QuadMesh, settings: FluidSettings) -> Result<Self, FluidError> {
        settings.validate()?;
        let scale = mesh.channel.hs;
        let dofs = DofMap::new(mesh, settings.pressure);
        let geometry = Geometry::new(mesh, scale);
        let positions: Vec<[f64; 2]> = dofs
            .velocity_node_positions(&geometry)
            .into_iter()
            .map(|[x, y]| [x * scale, y * scale])
            .collect();
        let constraints =
            channel_constraints(&dofs, &positions, settings.mean_velocity, mesh.channel.hs);
        let mut signs = vec![1i8; dofs.len()];
        for k in 0..dofs.pressure_dofs {
            signs[dofs.pressure_dof(k)] = -1;
        }
        let n = dofs.len();
        let assembler = Assembler::new(dofs, geometry);
        let mass = assembler.velocity_mass();
        let transfer = Transfer::new(
            mesh,
            settings.sampling,
            settings.stream_spline,
            settings.spreading,
        );
        Ok(ChannelFlow {
            mesh: mesh.clone(),
            settings,
            scale,
            assembler,
            constraints,
            positions,
            transfer,
            gauge: None,
            mass,
            signs,
            pattern_symmetric: None,
            pattern_coupled: None,
            cache: Vec::new(),
            pattern_oseen: None,
            step_operator: None,
            generation: 0,
            factorisations: 0,
            fixed_load: vec![0.0; n],
            committed: State {
                u: vec![0.0; n],
                u_prev: None,
                last_dt: 0.0,
                steps: 0,
                time: 0.0,
            },
            trial: None,
            trial_dt: 0.0,
            trial_gauge: None,
            history_load: None,
            steady: None,
            kink_transfer: None,
        })
    }

    pub fn dofs(&self) -> &DofMap {
        &self.assembler.dofs
    }

    /// Replace the boundary conditions: both velocity components fixed to `exact(x, y)` on
    /// the facets of `markers`, the rest natural (verification).
    pub fn set_exact_dirichlet(
        &mut self,
        markers: &[FacetMarker],
        exact: &dyn Fn(f64, f64) -> [f64; 2],
    ) {
        self.constraints = exact_constraints(self.dofs(), &self.positions, markers, exact);
        self.invalidate();
    }

    /// Add a body force `f(x, y)` (N/m³, x and y in m) to the momentum equation.
    pub fn add_body_force(&mut self, f: &dyn Fn(f64, f64) -> [f64; 2]) {
        let s = self.scale;
        let b = self.assembler.body_force_vector(&|x, y| f(x * s, y * s));
        self.add_fixed_load(&b);
    }

    /// `fixed_load += (ℓ²/μ) b` for `b = (f, v)̂` of a body force (the scaling of
    /// [`crate::assembly`]).
    fn add_fixed_load(&mut self, b: &[f64]) {
        let k = self.scale * self.scale / self.settings.viscosity;
        self.fixed_load
            .iter_mut()
            .zip(b)
            .for_each(|(l, v)| *l += k * v);
        self.steady = None;
    }

    /// Add a body force `f(x, y)` (N/m³, SI coordinates) integrated with the composite rule of
    /// [`Assembler::body_force_vector_composite`] (`subdivisions(c)` sub-cells a side in cell
    /// `c`, 0 to skip it): for a force that jumps inside cells.
    pub fn add_body_force_composite(
        &mut self,
        f: &dyn Fn(f64, f64) -> [f64; 2],
        subdivisions: &dyn Fn(usize) -> usize,
    ) {
        let s = self.scale;
        let b = self
            .assembler
            .body_force_vector_composite(&|x, y| f(x * s, y * s), subdivisions);
        self.add_fixed_load(&b);
    }

    /// Add a traction `g(x, y)` (Pa) on the outlet: the natural condition becomes
    /// `μ∂u/∂n − p n = g` (gradient form; verification).
    pub fn add_outlet_traction(&mut self, g: &dyn Fn(f64, f64) -> [f64; 2]) {
        let s = self.scale;
        let b = self
            .assembler
            .outlet_traction_vector(&|x, y| g(x * s, y * s));
        let k = s / self.settings.viscosity;
        self.fixed_load
            .iter_mut()
            .zip(&b)
            .for_each(|(l, v)| *l += k * v);
        self.steady = None;
    }

    fn invalidate(&mut self) {
        self.pattern_symmetric = None;
        self.pattern_coupled = None;
        self.pattern_oseen = None;
        self.step_operator = None;
        self.cache.clear();
        self.steady = None;
    }

    /// `ρℓ²/μ`: the scaled mass coefficient is this over dt.
    pub(crate) fn mass_factor(&self) -> f64 {
        self.settings.density * self.scale * self.scale / self.settings.viscosity
    }

    /// `ρℓ/μ`: the scaled convection coefficient.
    pub(crate) fn convection_factor(&self) -> f64 {
        self.settings.density * self.scale / self.settings.viscosity
    }

    fn symmetric_pattern(&mut self) -> Result<(), FluidError> {
        if self.pattern_symmetric.is_none() {
            let couple = self.settings.viscous_form == ViscousForm::Symmetric;
            let p = self.assembler.pattern(&self.constraints, couple);
            let order = crate::ordering::saddle_point_order(&self.assembler, &self.constraints)?;
            let s = Symbolic::ldlt(&p, Some(&order))?;
            self.pattern_symmetric = Some((p, s));
        }
        Ok(())
    }

    /// Index into the cache of the symmetric operator with mass coefficient `mass`
    /// (factorised on first use).
    pub(crate) fn symmetric_operator(&mut self, mass: f64) -> Result<usize, FluidError> {
        let key = mass.to_bits();
        if let Some(k) = self.cache.iter().position(|(m, _, _)| *m == key) {
            return Ok(k);
        }
        self.symmetric_pattern()?;
        let (pattern, symbolic) = self.pattern_symmetric.as_ref().expect("built above");
        let spec = OperatorSpec {
            mass,
            viscous: self.settings.viscous_form,
            convection: Convection::None,
        };
        let op = self
            .assembler
            .assemble_operator(&spec, &self.constraints, pattern);
        let f = Factorised::new(op.matrix, symbolic, &self.signs)?;
        self.factorisations += 1;
        if self.cache.len() == CACHE_SIZE {
            self.cache.remove(0);
        }
        self.cache.push((key, f, op.lift));
        Ok(self.cache.len() - 1)
    }

    /// Solve the cached operator `k` with the load `b` (scaled, full size): the lift moves to
    /// the right-hand side and the constrained rows take their values.
    pub(crate) fn solve_cached(&self, k: usize, mut b: Vec<f64>) -> Result<Vec<f64>, FluidError> {
        let (_, f, lift) = &self.cache[k];
        apply_constraints(&self.constraints, lift, &mut b);
        f.solve(&b)
    }

    /// The load vector of the fixed loads plus the point forces (SI in, scaled out).
    pub(crate) fn point_load<'a>(
        &self,
        points: &[[f64; 2]],
        forces: &'a [[f64; 2]],
    ) -> Result<PointLoad<'a>, FluidError> {
        if points.len() != forces.len() {
            return Err(FluidError::LengthMismatch(points.len(), forces.len()));
        }
        let set = PointSet::locate(&self.mesh, self.dofs(), points)?;
        let mut b = self.fixed_load.clone();
        let scale = 1.0 / self.settings.viscosity;
        let spread = if let (Some(kink), false) = (self.kink_transfer, points.is_empty()) {
            let (field, normal) = crate::transfer::kink_field::build(
                points,
                forces,
                self.settings.viscosity,
                kink,
                &|x| {
                    let ch = &self.mesh.channel;
                    (ch.length / self.mesh.nx as f64).max(ch.height(x) / self.mesh.ny as f64)
                },
            )?;
            let bulk = crate::transfer::kink_field::load_vector(
                &self.assembler,
                field.as_ref(),
                self.scale,
                kink.subcells,
            );
            b.iter_mut().zip(&bulk).for_each(|(bk, v)| *bk += v);
            std::borrow::Cow::Owned(normal)
        } else {
            std::borrow::Cow::Borrowed(forces)
        };
        self.transfer
            .spread(self.dofs(), &set, points, &spread, scale, &mut b);
        Ok((b, set, spread))
    }

    /// The steady problem with point forces: Stokes, or Navier–Stokes by Newton's method
    /// when `inertia = full`. Returns the full (scaled) solution.
    pub fn solve_steady(
        &mut self,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
    ) -> Result<Vec<f64>, FluidError> {
        let (b, set, spread) = self.point_load(points, forces)?;
        let k = self.symmetric_operator(0.0)?;
        let stokes = self.solve_cached(k, b.clone())?;
        let mut u = if self.settings.inertia != Inertia::Full {
            stokes
        } else {
            self.newton(stokes, &b)?
        };
        self.correct_pressure(&set, points, &spread, &mut u)?;
        Ok(u)
    }

    /// Under the adjoint stream-function spreading, add the pressure of the point forces'
    /// load that the spreading leaves out (`transfer::gauge`) to the solution `u`.
    pub(crate) fn correct_pressure(
        &mut self,
        set: &PointSet,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
        u: &mut [f64],
    ) -> Result<(), FluidError> {
        if let Some(d) = self.gauge_load(set, points, forces)? {
            self.apply_gauge(&d, u)?;
        }
        Ok(())
    }

    /// The load difference `d = (Wᵀ − Sᵀ)F` whose pressure the adjoint stream-function
    /// spreading leaves out (`None` under another spreading or without points); builds the
    /// gauge on first use.
    pub(crate) fn gauge_load(
        &mut self,
        set: &PointSet,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
    ) -> Result<Option<Vec<f64>>, FluidError> {
        if !self.transfer.spreads_through_the_stream_function() || points.is_empty() {
            return Ok(None);
        }
        if self.gauge.is_none() {
            let k = self.symmetric_operator(0.0)?;
            let nv = self.dofs().velocity_nodes;
            let mut lumped = vec![0.0; nv];
            let mass = self.mass_matrix();
            for c in 0..mass.n {
                for e in mass.col_ptr[c]..mass.col_ptr[c + 1] {
                    lumped[c] += mass.values[e];
                }
            }
            let weights: Vec<f64> = (0..2 * nv).map(|i| 1.0 / lumped[i % nv]).collect();
            let gauge = crate::transfer::gauge::PressureGauge::new(
                &self.cache[k].1.matrix,
                self.dofs(),
                &weights,
                self.assembler.inlet_pressure_weights(),
            )?;
            self.gauge = Some(gauge);
        }
        let scale = 1.0 / self.settings.viscosity;
        Ok(Some(self.transfer.spreading_difference(
            self.dofs(),
            set,
            points,
            forces,
            scale,
        )))
    }

    /// Add the gauge pressure of the load difference `d` to `u` (one solve).
    pub(crate) fn apply_gauge(&self, d: &[f64], u: &mut [f64]) -> Result<(), FluidError> {
        let gauge = self.gauge.as_ref().expect("gauge_load built it");
        let g = gauge.correction(d)?;
        gauge.apply(&g, u);
        Ok(())
    }

    /// The inlet pressure (Pa) the gauge correction of `d` would add (no solve): the mean over
    /// the inlet's height (`Hs`, or `2Hs` in the full channel), as [`Self::inlet_pressure_of`].
    pub(crate) fn gauge_inlet_pressure(&self, d: &[f64]) -> f64 {
        let gauge = self.gauge.as_ref().expect("gauge_load built it");
        self.settings.viscosity / self.mesh.inlet_height() * gauge.inlet_functional(d)
    }

    /// Newton's method for `K u + c(u·∇u, v) = b`: each iteration solves
    /// `J(w) u = b + c(w·∇w, v)` (the update written for the new iterate, which carries the
    /// Dirichlet values itself).
    fn newton(&mut self, mut w: Vec<f64>, b: &[f64]) -> Result<Vec<f64>, FluidError> {
        let c = self.convection_factor();
        let NewtonSettings {
            max_iterations,
            tolerance,
        } = self.settings.newton;
        let nvel = 2 * self.dofs().velocity_nodes;
        let mut update = f64::INFINITY;
        for _ in 0..max_iterations {
            let spec = OperatorSpec {
                mass: 0.0,
                viscous: self.settings.viscous_form,
                convection: Convection::Newton {
                    w: &w,
                    coefficient: c,
                },
            };
            if self.pattern_coupled.is_none() {
                let p = self.assembler.pattern(&self.constraints, true);
                let s = Symbolic::lu(&p)?;
                self.pattern_coupled = Some((p, s));
            }
            let (pattern, symbolic) = self.pattern_coupled.as_ref().expect("built above");
            let op = self
                .assembler
                .assemble_operator(&spec, &self.constraints, pattern);
            let f = Factorised::new(op.matrix, symbolic, &self.signs)?;
            self.factorisations += 1;
            let mut rhs = self.assembler.convection_vector(&w);
            rhs.iter_mut().zip(b).for_each(|(r, bi)| *r = bi + c * *r);
            apply_constraints(&self.constraints, &op.lift, &mut rhs);
            let u = f.solve(&rhs)?;
            let du = u[..nvel]
                .iter()
                .zip(&w[..nvel])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let un = u[..nvel].iter().map(|a| a.abs()).fold(0.0, f64::max);
            update = if un > 0.0 { du / un } else { du };
            w = u;
            if update <= tolerance {
                return Ok(w);
            }
        }
        Err(FluidError::Newton {
            iterations: max_iterations,
            update,
            tolerance,
        })
    }

    /// The steady single-phase flow (no capsule) at the settings' `V̄`; returns the inlet
    /// pressure `p_in − p_out` (Pa). The solution is kept for [`ChannelFlow::set_initial_steady`].
    pub fn steady_single_phase(&mut self) -> Result<f64, FluidError> {
        let u = self.solve_steady(&[], &[])?;
        let p = self.inlet_pressure_of(&u);
        self.steady = Some(u);
        Ok(p)
    }

    /// `p_in = (1/h) ∫_inlet p dy` (Pa), the mean over the inlet of height `h = Hs` (half
    /// channel) or `2Hs` (full), of a full scaled solution vector.
    pub fn inlet_pressure_of(&self, u: &[f64]) -> f64 {
        self.settings.viscosity / self.mesh.inlet_height()
            * self.assembler.inlet_pressure_integral(u)
    }

    /// How many numeric factorisations this solver has done (a semi-implicit step costs one,
    /// its further trials none; symmetric operators one per distinct dt).
    pub fn factorisations(&self) -> usize {
        self.factorisations
    }

    /// The committed state.
    pub fn state(&self) -> &State {
        &self.committed
    }

    /// Velocities (m/s) of the committed state at `points` (m).
    pub fn velocity_at(&self, points: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, FluidError> {
        let set = PointSet::locate(&self.mesh, self.dofs(), points)?;
        Ok(self
            .transfer
            .sample(self.dofs(), &set, points, &self.committed.u))
    }

    /// Pressure (Pa) of a full scaled solution at `(x, y)` (m).
    pub fn pressure_of(&self, u: &[f64], x: f64, y: f64) -> Result<f64, FluidError> {
        let loc = self
            .mesh
            .locate(x, y)
            .ok_or(FluidError::PointOutside { index: 0, x, y })?;
        let dofs = self.dofs();
        let (p, np) = dofs.cell_pressure(loc.cell);
        let psi = dofs.pressure_basis(loc.xi, loc.eta);
        let pt: f64 = (0..np).map(|k| psi[k] * u[dofs.pressure_dof(p[k])]).sum();
        Ok(pt * self.settings.viscosity / self.scale)
    }

    /// The scaled mass matrix (velocity nodes).
    pub(crate) fn mass_matrix(&self) -> &CscMatrix {
        &self.mass
    }

    pub(crate) fn steady_solution(&self) -> Option<&Vec<f64>> {
        self.steady.as_ref()
    }
}

/// `b_F −= lift_F`, `b_D = g_D`.
pub(crate) fn apply_constraints(c: &Constraints, lift: &[f64], b: &mut [f64]) {
    for (k, bk) in b.iter_mut().enumerate() {
        if c.fixed[k] {
            *bk = c.values[k];
        } else {
            *bk -= lift[k];
        }
    }
}
