//! Time stepping: trial steps from the committed state, commit / rewind, checkpoints.
//!
//! BDF2 with a variable step (`ω = Δt/Δt_prev`, after a dt halving):
//! `(ρ/Δt)[(1+2ω)/(1+ω) uⁿ⁺¹ − (1+ω) uⁿ + ω²/(1+ω) uⁿ⁻¹]`, which is
//! `ρ/(2Δt)(3uⁿ⁺¹ − 4uⁿ + uⁿ⁻¹)` at constant step; BDF1 `ρ/Δt (uⁿ⁺¹ − uⁿ)` on the first
//! step (`c₀ = (1+2ω)/(1+ω)`, `c₁ = 1+ω`, `c₂ = −ω²/(1+ω)` of the FEniCSx solver).
//!
//! Convection (`inertia = full`) is semi-implicit, as in `fenicsx_fluid/solver.py`: the step
//! solves
//!
//! `(ρc₀/Δt)(u, v) + a_visc(u, v) + ρ((w·∇)u, v) − (p, ∇·v) − (q, ∇·u)
//!   = (ρ/Δt)(c₁uⁿ + c₂uⁿ⁻¹, v) + Σ_j F_j·v(X_j)`
//!
//! with the advecting velocity `w = (1+ω)uⁿ − ω uⁿ⁻¹` (BDF2, the linear extrapolation to
//! `tⁿ⁺¹`) or `w = uⁿ` (BDF1 and the first step), so the step stays linear and keeps the
//! order of the BDF scheme. The matrix depends on `w`, i.e. on the committed state: it is
//! assembled and LU-factorised once per step (the symbolic LU reused from step to step) and
//! shared by every trial of that step (the coupling iterations), keyed by `(Δt, generation
//! of the committed state)`.

use super::{apply_constraints, ChannelFlow, State};
use crate::assembly::{Convection, OperatorSpec};
use crate::linear::{Factorised, Symbolic};
use crate::FluidError;
use capsule_case::case::{Inertia, TimeScheme};
use serde::{Deserialize, Serialize};

/// What a trial step returns (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutput {
    /// `u^{n+1}(X_j)` (m/s).
    pub velocities: Vec<[f64; 2]>,
    /// `p_in − p_out` (Pa).
    pub inlet_pressure: f64,
}

/// A restartable copy of the committed state (plain vectors).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub unknowns: usize,
    pub state: State,
}

impl ChannelFlow {
    /// Fluid at rest (the paper's initial state), committed. The inlet profile is imposed
    /// from the first step on (start-up transient, docs/PHYSICS.md §4).
    pub fn set_initial_rest(&mut self) {
        let n = self.dofs().len();
        self.committed = State {
            u: vec![0.0; n],
            u_prev: None,
            last_dt: 0.0,
            steps: 0,
            time: 0.0,
        };
        self.generation += 1;
        self.trial = None;
        self.trial_gauge = None;
    }

    /// The steady single-phase flow as the committed initial state.
    pub fn set_initial_steady(&mut self) -> Result<(), FluidError> {
        if self.steady_solution().is_none() {
            self.steady_single_phase()?;
        }
        let u = self.steady_solution().expect("computed above").clone();
        self.committed = State {
            u,
            u_prev: None,
            last_dt: 0.0,
            steps: 0,
            time: 0.0,
        };
        self.generation += 1;
        self.trial = None;
        self.trial_gauge = None;
        Ok(())
    }

    /// Trial solve of one step of size `dt` (s) from the committed state with point forces
    /// `forces[j]` (N/m) at `points[j]` (m). A new call discards the previous trial.
    pub fn trial_step(
        &mut self,
        dt: f64,
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
    ) -> Result<StepOutput, FluidError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(FluidError::InvalidSetting {
                key: "time.dt",
                value: format!("{dt}"),
                expected: "a positive finite step",
            });
        }
        let (mut b, set, spread) = self.point_load(points, forces)?;
        let inertia = self.settings.inertia;
        let u = if inertia == Inertia::None {
            let k = self.symmetric_operator(0.0)?;
            self.solve_cached(k, b)?
        } else {
            let m = self.mass_factor() / dt;
            let un = &self.committed.u;
            let nvel = 2 * self.dofs().velocity_nodes;
            let bdf2 = self.settings.time_scheme == TimeScheme::Bdf2
                && self.committed.u_prev.is_some()
                && self.committed.last_dt > 0.0;
            // History h = c₁uⁿ + c₂uⁿ⁻¹ (velocity part) and the advecting velocity w.
            let (a0, history, extrap): (f64, Vec<f64>, Vec<f64>) = if bdf2 {
                let up = self.committed.u_prev.as_ref().expect("checked");
                let w = dt / self.committed.last_dt;
                let h = (0..nvel)
                    .map(|k| (1.0 + w) * un[k] - w * w / (1.0 + w) * up[k])
                    .collect();
                let e = (0..un.len())
                    .map(|k| (1.0 + w) * un[k] - w * up[k])
                    .collect();
                ((1.0 + 2.0 * w) / (1.0 + w), h, e)
            } else {
                (1.0, un[..nvel].to_vec(), un.clone())
            };
            // (ρ/Δt)·M·h is the same for every trial of a step: computed once.
            let key = (dt.to_bits(), self.generation);
            if !matches!(&self.history_load, Some((k, _)) if *k == key) {
                let nv = self.dofs().velocity_nodes;
                let mut load = vec![0.0; nvel];
                for d in 0..2 {
                    self.mass_matrix().matvec(
                        &history[d * nv..(d + 1) * nv],
                        &mut load[d * nv..(d + 1) * nv],
                    );
                }
                load.iter_mut().for_each(|v| *v *= m);
                self.history_load = Some((key, load));
            }
            let (_, load) = self.history_load.as_ref().expect("computed above");
            b.iter_mut().zip(load).for_each(|(bk, lk)| *bk += lk);
            if inertia == Inertia::Full {
                self.semi_implicit_operator(dt, a0 * m, &extrap)?;
                let (_, f, lift) = self.step_operator.as_ref().expect("built above");
                apply_constraints(&self.constraints, lift, &mut b);
                f.solve(&b)?
            } else {
                let k = self.symmetric_operator(a0 * m)?;
                self.solve_cached(k, b)?
            }
        };
        // The gauge pressure of the trial enters its inlet pressure through the gauge's
        // functional; the field is corrected once, at commit (`transfer::gauge`).
        let gauge = self.gauge_load(&set, points, &spread)?;
        let gauge_inlet = gauge.as_ref().map_or(0.0, |d| self.gauge_inlet_pressure(d));
        let out = StepOutput {
            velocities: self.transfer.sample(self.dofs(), &set, points, &u),
            inlet_pressure: self.inlet_pressure_of(&u) + gauge_inlet,
        };
        self.trial = Some(u);
        self.trial_dt = dt;
        self.trial_gauge = gauge;
        Ok(out)
    }

    /// The semi-implicit step operator `mass·M + K + c((w·∇)·, ·)` (scaled) for a step of size
    /// `dt` from the committed state, assembled and factorised unless this step already has it.
    fn semi_implicit_operator(&mut self, dt: f64, mass: f64, w: &[f64]) -> Result<(), FluidError> {
        let key = (dt.to_bits(), self.generation);
        if matches!(&self.step_operator, Some((k, _, _)) if *k == key) {
            return Ok(());
        }
        self.step_operator = None; // free the old factors before building the new ones
        let spec = OperatorSpec {
            mass,
            viscous: self.settings.viscous_form,
            convection: Convection::Oseen {
                w,
                coefficient: self.convection_factor(),
            },
        };
        if self.pattern_oseen.is_none() {
            let p = self
                .assembler
                .pattern(&self.constraints, spec.couples_components());
            let s = Symbolic::lu(&p)?;
            self.pattern_oseen = Some((p, s));
        }
        let (pattern, symbolic) = self.pattern_oseen.as_ref().expect("built above");
        let op = self
            .assembler
            .assemble_operator(&spec, &self.constraints, pattern);
        let f = Factorised::new(op.matrix, symbolic, &self.signs)?;
        self.factorisations += 1;
        self.step_operator = Some((key, f, op.lift));
        Ok(())
    }

    /// Accept the last trial as `uⁿ⁺¹`.
    pub fn commit(&mut self) -> Result<(), FluidError> {
        let mut u = self.trial.take().ok_or(FluidError::NoTrial("commit"))?;
        if let Some(d) = self.trial_gauge.take() {
            if let Err(e) = self.apply_gauge(&d, &mut u) {
                // Nothing committed: the trial stays as it was, to commit or rewind.
                self.trial = Some(u);
                self.trial_gauge = Some(d);
                return Err(e);
            }
        }
        self.generation += 1;
        let old = std::mem::replace(&mut self.committed.u, u);
        self.committed.u_prev = Some(old);
        self.committed.last_dt = self.trial_dt;
        self.committed.steps += 1;
        self.committed.time += self.trial_dt;
        Ok(())
    }

    /// Drop the last trial (the committed state is unchanged).
    pub fn rewind(&mut self) {
        self.trial = None;
        self.trial_gauge = None;
    }

    /// The committed inlet pressure (Pa).
    pub fn inlet_pressure(&self) -> f64 {
        self.inlet_pressure_of(&self.committed.u)
    }

    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            unknowns: self.dofs().len(),
            state: self.committed.clone(),
        }
    }

    pub fn restore(&mut self, c: &Checkpoint) -> Result<(), FluidError> {
        let n = self.dofs().len();
        let ok = c.unknowns == n
            && c.state.u.len() == n
            && c.state.u_prev.as_ref().is_none_or(|p| p.len() == n);
        if !ok {
            return Err(FluidError::Checkpoint(format!(
                "it holds {} unknowns, this mesh and discretisation have {n}",
                c.state.u.len()
            )));
        }
        self.committed = c.state.clone();
        self.generation += 1;
        self.trial = None;
        self.trial_gauge = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
    use capsule_case::case::{Inertia, MeshSpec, Sampling, Spreading, TimeScheme, ViscousForm};
    use capsule_case::mesh::QuadMesh;
    use capsule_case::Channel;

    /// Under the adjoint stream-function spreading a trial's inlet pressure includes the
    /// gauge pressure through the gauge's functional (no solve), and the committed field is
    /// corrected at commit: the committed field's inlet pressure, integrated on the field,
    /// must equal what the trial reported — and differ from the trial's uncorrected field's.
    #[test]
    fn the_trial_inlet_pressure_is_that_of_the_field_corrected_at_commit() {
        let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
        let mesh = QuadMesh::channel(&channel, &MeshSpec { nx: 40, ny: 6 });
        let settings = FluidSettings {
            density: 1000.0,
            viscosity: 1e-3,
            pressure: PressureSpace::P1Disc,
            viscous_form: ViscousForm::Gradient,
            inertia: Inertia::Unsteady,
            time_scheme: TimeScheme::Bdf2,
            mean_velocity: 1e-3,
            newton: NewtonSettings::default(),
            sampling: Sampling::StreamFunction,
            stream_spline: capsule_case::case::StreamSpline::Interpolating,
            spreading: Spreading::Adjoint,
        };
        let mut f = ChannelFlow::new(&mesh, settings).unwrap();
        f.set_initial_rest();
        // A ring of points with forces pointing outwards (a pre-stressed capsule's are
        // inwards): a pressure load the stream-function spreading alone leaves out.
        let n = 60;
        let (xc, a) = (1.2e-3, 0.15e-3);
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let th = std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
                [xc + a * th.cos(), a * th.sin()]
            })
            .collect();
        let forces: Vec<[f64; 2]> = pts
            .iter()
            .map(|p| [1e-7 * (p[0] - xc) / a, 1e-7 * p[1] / a])
            .collect();
        for step in 0..3 {
            let out = f.trial_step(1e-3, &pts, &forces).unwrap();
            let uncorrected = f.inlet_pressure_of(f.trial.as_ref().unwrap());
            f.commit().unwrap();
            let committed = f.inlet_pressure_of(&f.state().u);
            assert_eq!(committed, f.inlet_pressure());
            assert!(
                (out.inlet_pressure - committed).abs() <= 1e-12 * committed.abs(),
                "step {step}: trial {} Pa, committed field {committed} Pa",
                out.inlet_pressure
            );
            // The gauge's share is a small part of the start-up pressure, but far above the
            // tolerance of the equality above (measured: 3.8e-8 Pa at step 0 of ~7 Pa).
            let share = (out.inlet_pressure - uncorrected).abs();
            assert!(
                share > 1e3 * 1e-12 * committed.abs(),
                "step {step}: the gauge's share {share} Pa is too small to test"
            );
        }
    }
}
