//! The in-process Rust FEM fluid (`capsule-fluid`) behind the [`FluidSolver`] trait.
//!
//! Built from a validated case: the case's mesh (`Case::quad_mesh`), its fluid settings
//! (discretisation, viscous form, the resolved inertia, time scheme) and its flow (`V̄`,
//! initial state). Positions, forces, velocities and pressures cross this door in SI; the
//! solver scales internally. `coupling.kink_correction = "field"` switches on the solver's
//! membrane-frame kink field (`KinkSettings::membrane_frame`).

use capsule_case::case::Case;
use capsule_case::case::{InitialFlow, KinkCorrection};
use capsule_coupling::fluid::{create_dir, FluidError, FluidSolver, StepResult};
use capsule_fluid::transfer::kink_field::KinkSettings;
use capsule_fluid::{ChannelFlow, FluidSettings, NewtonSettings, PressureSpace};
use nalgebra::Vector2;
use std::path::Path;

/// The pure-Rust FEM fluid solver of a case.
pub struct RustFem {
    flow: ChannelFlow,
    initial: InitialFlow,
    single_phase: Option<f64>,
}

/// The case's fluid settings (discretisation, viscous form, the resolved inertia, time scheme,
/// V̄, the transfer): what both in-process fluids build their `ChannelFlow` from.
pub(crate) fn fluid_settings(case: &Case) -> Result<FluidSettings, FluidError> {
    let pressure = PressureSpace::from_discretisation(case.fluid.discretisation).map_err(|e| {
        FluidError::Other(format!(
            "{}: fluid.discretisation: {e}",
            case.source.display()
        ))
    })?;
    Ok(FluidSettings {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        pressure,
        viscous_form: case.fluid.viscous_form,
        inertia: case.resolved_inertia().0,
        time_scheme: case.fluid.time_scheme,
        mean_velocity: case.flow.mean_velocity,
        newton: NewtonSettings::default(),
        sampling: case.coupling.sampling,
        stream_spline: case.coupling.stream_spline,
        spreading: case.coupling.spreading,
    })
}

pub(crate) fn convert(e: capsule_fluid::FluidError) -> FluidError {
    match e {
        capsule_fluid::FluidError::PointOutside { x, y, .. } => FluidError::PointOutside { x, y },
        capsule_fluid::FluidError::Residual { .. }
        | capsule_fluid::FluidError::Factorisation(_)
        | capsule_fluid::FluidError::Newton { .. } => FluidError::Solve(e.to_string()),
        other => FluidError::Other(other.to_string()),
    }
}

impl RustFem {
    /// Discretise the case's channel with its fluid settings.
    pub fn new(case: &Case) -> Result<Self, FluidError> {
        let settings = fluid_settings(case)?;
        let mut flow = ChannelFlow::new(&case.quad_mesh(), settings).map_err(convert)?;
        if case.coupling.kink_correction == KinkCorrection::Field {
            flow.kink_transfer = Some(KinkSettings::membrane_frame());
        }
        Ok(RustFem {
            flow,
            initial: case.flow.initial,
            single_phase: None,
        })
    }

    /// The wrapped solver (diagnostics, tests).
    pub fn solver(&self) -> &ChannelFlow {
        &self.flow
    }

    /// The wrapped solver, to set its study options (`ChannelFlow::kink_transfer`).
    pub fn solver_mut(&mut self) -> &mut ChannelFlow {
        &mut self.flow
    }
}

impl FluidSolver for RustFem {
    fn name(&self) -> String {
        format!("rust {}", self.flow.settings.pressure.name())
    }

    fn initialise(&mut self) -> Result<(), FluidError> {
        match self.initial {
            InitialFlow::Rest => {
                self.flow.set_initial_rest();
                Ok(())
            }
            InitialFlow::Steady => self.flow.set_initial_steady().map_err(convert),
        }
    }

    fn solve_step(
        &mut self,
        dt: f64,
        positions: &[Vector2<f64>],
        forces: &[Vector2<f64>],
    ) -> Result<StepResult, FluidError> {
        let pts: Vec<[f64; 2]> = positions.iter().map(|p| [p.x, p.y]).collect();
        let fs: Vec<[f64; 2]> = forces.iter().map(|f| [f.x, f.y]).collect();
        let out = self.flow.trial_step(dt, &pts, &fs).map_err(convert)?;
        Ok(StepResult {
            velocities: out
                .velocities
                .iter()
                .map(|v| Vector2::new(v[0], v[1]))
                .collect(),
            inlet_pressure: out.inlet_pressure,
        })
    }

    fn commit(&mut self) -> Result<(), FluidError> {
        self.flow.commit().map_err(convert)
    }

    fn rewind(&mut self) -> Result<(), FluidError> {
        self.flow.rewind();
        Ok(())
    }

    fn single_phase_pressure(&mut self) -> Result<f64, FluidError> {
        if let Some(p) = self.single_phase {
            return Ok(p);
        }
        let p = self.flow.steady_single_phase().map_err(convert)?;
        self.single_phase = Some(p);
        Ok(p)
    }

    /// Writes `dir/fields/fluid_NNNNNN.vtu` (`dir` is the run directory).
    fn write_fields(&mut self, dir: &Path, step: usize, _t: f64) -> Result<(), FluidError> {
        let fields = dir.join("fields");
        create_dir(&fields)?;
        self.flow
            .write_vtu(&fields.join(format!("fluid_{step:06}.vtu")))
            .map_err(convert)
    }

    /// Writes `dir/rust_fem.json`: `capsule_fluid::Checkpoint` (the committed unknowns in the
    /// solver's scaled units, `u_prev` for BDF2, the last dt, the step count, the time) as
    /// JSON. Numbers are written in shortest round-trip form and read back with serde_json's
    /// `float_roundtrip` parser (a feature this crate declares in its Cargo.toml; the test
    /// `checkpoint_json_is_bit_exact` fails if it is not), so the restore is bit for bit.
    fn checkpoint(&mut self, dir: &Path) -> Result<(), FluidError> {
        create_dir(dir)?;
        let path = dir.join(CHECKPOINT_FILE);
        let text = serde_json::to_string(&self.flow.checkpoint())
            .map_err(|e| FluidError::Other(format!("{}: {e}", path.display())))?;
        std::fs::write(&path, text)
            .map_err(|e| FluidError::Other(format!("{}: {e}", path.display())))
    }

    fn restore(&mut self, dir: &Path) -> Result<(), FluidError> {
        let path = dir.join(CHECKPOINT_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            FluidError::Other(format!(
                "{}: {e} (no checkpoint of the rust fluid there)",
                path.display()
            ))
        })?;
        let checkpoint: capsule_fluid::Checkpoint = serde_json::from_str(&text).map_err(|e| {
            FluidError::Other(format!(
                "{}: not a rust fluid checkpoint: {e}",
                path.display()
            ))
        })?;
        self.flow
            .restore(&checkpoint)
            .map_err(|e| FluidError::Other(format!("{}: {e}", path.display())))
    }
}

/// The file [`RustFem`]'s checkpoint writes in its directory.
pub const CHECKPOINT_FILE: &str = "rust_fem.json";

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_case(extra: &str) -> Case {
        let text = format!(
            "[mesh]\nnx = 48\nny = 6\n[fluid]\ndensity = 1000.0\nviscosity = 1.0e-3\n{extra}\n\
             [flow]\nreynolds = 1.0\n[time]\ndt = 1.0e-3\nend = 0.01\n"
        );
        Case::from_str(&text, "seed_test.toml").expect("valid case")
    }

    #[test]
    fn name_and_single_phase_pressure_follow_the_case() {
        let case = seed_case("discretisation = \"q2-q1\"");
        let mut f = RustFem::new(&case).unwrap();
        assert_eq!(f.name(), "rust q2-q1");
        let p = f.single_phase_pressure().unwrap();
        // Lubrication estimate of the same channel, within the 2 % docs/PHYSICS.md §5 quotes.
        let lub = case
            .channel
            .lubrication_pressure_drop(case.fluid.viscosity, case.flow.mean_velocity);
        assert!((p / lub - 1.0).abs() < 0.03, "{p} vs lubrication {lub}");
    }

    #[test]
    fn a_trial_step_from_rest_and_rewind_leave_the_state() {
        let case = seed_case("");
        let mut f = RustFem::new(&case).unwrap();
        assert_eq!(f.name(), "rust q2-p1disc");
        f.initialise().unwrap();
        let x = [Vector2::new(1e-3, 1e-4)];
        let zero = [Vector2::zeros()];
        let a = f.solve_step(1e-3, &x, &zero).unwrap();
        f.rewind().unwrap();
        let b = f.solve_step(1e-3, &x, &zero).unwrap();
        assert_eq!(a, b, "a rewound trial must repeat exactly");
        // Start-up spike (docs/PHYSICS.md §4): far above the steady value at dt = 1e-3.
        assert!(a.inlet_pressure > 10.0 * f.single_phase_pressure().unwrap());
        f.commit().unwrap();
        let outside = [Vector2::new(5e-3, 1e-4)];
        assert!(matches!(
            f.solve_step(1e-3, &outside, &zero),
            Err(FluidError::PointOutside { .. })
        ));
    }

    #[test]
    fn checkpoint_json_is_bit_exact() {
        // 17-digit values where a naive decimal parser (significand · 10^e) is off by an ulp.
        let values: Vec<f64> = (0..2000u64)
            .map(|k| {
                f64::from_bits(
                    0x3f00_0000_0000_0000 + k.wrapping_mul(0x9e37_79b9_7f4a_7c15) % (1 << 62),
                )
            })
            .filter(|v| v.is_finite())
            .collect();
        let text = serde_json::to_string(&values).unwrap();
        let back: Vec<f64> = serde_json::from_str(&text).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&values));
    }

    #[test]
    fn restored_checkpoint_continues_bit_for_bit() {
        let case = seed_case("time_scheme = \"bdf2\"");
        let mut f = RustFem::new(&case).unwrap();
        f.initialise().unwrap();
        let x = [Vector2::new(1e-3, 1e-4), Vector2::new(1.2e-3, 0.5e-4)];
        let force = [Vector2::new(1e-6, -2e-6), Vector2::new(-1e-6, 3e-6)];
        for _ in 0..2 {
            f.solve_step(1e-3, &x, &force).unwrap();
            f.commit().unwrap();
        }
        let dir = std::env::temp_dir().join(format!("capsule-rustfem-ck-{}", std::process::id()));
        f.checkpoint(&dir).unwrap();
        let a = f.solve_step(1e-3, &x, &force).unwrap();
        // A fresh solver of the same case, restored: the BDF2 step (u and u_prev) repeats.
        let mut g = RustFem::new(&case).unwrap();
        g.initialise().unwrap();
        g.restore(&dir).unwrap();
        let b = g.solve_step(1e-3, &x, &force).unwrap();
        assert_eq!(a, b);
        // A fresh solver that was not restored differs (the checkpoint carries the state).
        let mut h = RustFem::new(&case).unwrap();
        h.initialise().unwrap();
        assert_ne!(h.solve_step(1e-3, &x, &force).unwrap(), a);
        // Another mesh refuses it, naming the file.
        let text = "[mesh]\nnx = 24\nny = 6\n[fluid]\ndensity = 1000.0\nviscosity = 1.0e-3\n\
                    [flow]\nreynolds = 1.0\n[time]\ndt = 1.0e-3\nend = 0.01\n";
        let other = Case::from_str(text, "other.toml").unwrap();
        let err = RustFem::new(&other)
            .unwrap()
            .restore(&dir)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(CHECKPOINT_FILE) && err.contains("unknowns"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        let err = g.restore(&dir).unwrap_err().to_string();
        assert!(err.contains("no checkpoint"), "{err}");
    }

    #[test]
    fn unsupported_discretisation_is_a_clear_error() {
        let case = seed_case("discretisation = \"q3-q2\"");
        let err = RustFem::new(&case).err().expect("q3-q2 is FEniCSx only");
        assert!(err.to_string().contains("q2-p1disc or q2-q1"), "{err}");
    }
}
