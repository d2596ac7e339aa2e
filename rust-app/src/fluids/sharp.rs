//! The sharp-interface reference fluid (`--fluid sharp`) behind the [`FluidSolver`] trait:
//! quasi-steady Stokes with the membrane's load held exactly on the membrane
//! (`capsule_fluid::solver::sharp`: the free-space single layer of the load plus a smooth
//! Q2–P1disc correction for the walls, inlet and outlet). It judges the immersed boundary's
//! transfer, so it uses none of it; docs/STUDIES.md §3, "A sharp reference", measures it.
//!
//! **The load.** The coupler hands over the Eq. 18 nodal forces `F_k`; the line load is
//! `f_k = F_k/Δs_k`, `Δs_k` the node's share of its ring (half of each adjacent segment; on a
//! half ring the axis nodes have only one). A half ring (the half channel, Eq. 15) is mirrored
//! into the closed polygon of the whole capsule; its axis nodes carry only the x load, the
//! y parts of the two halves cancelling there.
//!
//! **What a case must be.** `fluid.inertia = "none"` (the fluid has no state: `dt` and the
//! history are unused), `coupling.kink_correction = "none"` (there is no kink to correct) and
//! `output.fields_every = 0` (the singular part lives on the membrane, not on the mesh's
//! nodes). Anything else is refused before the run, naming the key.

use super::rust_fem::{convert, fluid_settings};
use capsule_case::case::{Case, Inertia, KinkCorrection};
use capsule_coupling::fluid::{create_dir, FluidError, FluidSolver, StepResult};
use capsule_fluid::single_layer::{LoadedPolygon, SingleLayer};
use capsule_fluid::ChannelFlow;
use capsule_membrane::{MembraneSet, RingKind};
use nalgebra::Vector2;
use std::ops::Range;
use std::path::Path;

/// The sharp Stokes fluid of a case.
pub struct SharpStokes {
    flow: ChannelFlow,
    viscosity: f64,
    rings: Vec<(Range<usize>, RingKind)>,
    single_phase: Option<f64>,
}

impl SharpStokes {
    pub fn new(case: &Case) -> Result<Self, FluidError> {
        let refuse = |key: &str, value: String, expected: &str| {
            Err(FluidError::Other(format!(
                "{}: {key} = {value}: the sharp fluid (quasi-steady Stokes with the membrane \
                 exact) expects {expected}",
                case.source.display()
            )))
        };
        let (inertia, _) = case.resolved_inertia();
        if inertia != Inertia::None {
            return refuse(
                "fluid.inertia",
                format!("{:?} (resolved)", inertia).to_lowercase(),
                "\"none\"",
            );
        }
        if case.coupling.kink_correction != KinkCorrection::None {
            return refuse(
                "coupling.kink_correction",
                format!("\"{}\"", case.coupling.kink_correction.name()),
                "\"none\" (the membrane is sharp: there is no kink to correct)",
            );
        }
        if case.output.fields_every != 0 {
            return refuse(
                "output.fields_every",
                case.output.fields_every.to_string(),
                "0 (its singular part lives on the membrane; it writes no fields)",
            );
        }
        let settings = fluid_settings(case)?;
        let flow = ChannelFlow::new(&case.quad_mesh(), settings).map_err(convert)?;
        let (membrane, _) = MembraneSet::from_case(case);
        let kind = membrane.kind();
        let rings = membrane.ranges().into_iter().map(|r| (r, kind)).collect();
        Ok(SharpStokes {
            flow,
            viscosity: case.fluid.viscosity,
            rings,
            single_phase: None,
        })
    }

    /// The closed polygons of the rings with their line loads, and the polygon node of every
    /// membrane point.
    fn layer(
        &self,
        positions: &[Vector2<f64>],
        forces: &[Vector2<f64>],
    ) -> Result<(SingleLayer, Vec<(usize, usize)>), FluidError> {
        let expected = self.rings.last().map_or(0, |(r, _)| r.end);
        if positions.is_empty() && forces.is_empty() {
            // The single-phase flow (the run's start-up probe): no membrane.
            return Ok((SingleLayer::new(Vec::new(), self.viscosity), Vec::new()));
        }
        if positions.len() != expected || forces.len() != expected {
            return Err(FluidError::Other(format!(
                "the sharp fluid got {} points and {} forces; its membranes have {expected} \
                 (or none, for the single-phase flow)",
                positions.len(),
                forces.len()
            )));
        }
        let mut polygons = Vec::with_capacity(self.rings.len());
        let mut nodes = Vec::with_capacity(expected);
        for (p, (range, kind)) in self.rings.iter().enumerate() {
            let x = &positions[range.clone()];
            let f = &forces[range.clone()];
            let n = x.len();
            let closed = *kind == RingKind::Closed;
            let seg = |a: usize, b: usize| (x[b] - x[a]).norm();
            let share = |k: usize| match (closed, k) {
                (true, _) => 0.5 * (seg((k + n - 1) % n, k) + seg(k, (k + 1) % n)),
                (false, 0) => 0.5 * seg(0, 1),
                (false, k) if k == n - 1 => 0.5 * seg(n - 2, n - 1),
                (false, k) => 0.5 * (seg(k - 1, k) + seg(k, k + 1)),
            };
            let mut points: Vec<[f64; 2]> = x.iter().map(|v| [v.x, v.y]).collect();
            let mut density: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let d = f[k] / share(k);
                    let on_axis = !closed && (k == 0 || k == n - 1);
                    [d.x, if on_axis { 0.0 } else { d.y }]
                })
                .collect();
            if !closed {
                for k in (1..n - 1).rev() {
                    points.push([x[k].x, -x[k].y]);
                    density.push([density[k][0], -density[k][1]]);
                }
            }
            polygons.push(LoadedPolygon { points, density });
            nodes.extend((0..n).map(|k| (p, k)));
        }
        Ok((SingleLayer::new(polygons, self.viscosity), nodes))
    }

    /// What a checkpoint records: the mesh the fluid was built on.
    fn mesh_tag(&self) -> String {
        let d = self.flow.dofs();
        format!("sharp stokes on {}x{} cells", d.nx, d.ny)
    }
}

/// The file [`SharpStokes`]'s checkpoint writes in its directory.
pub const CHECKPOINT_FILE: &str = "sharp_stokes.json";

impl FluidSolver for SharpStokes {
    fn name(&self) -> String {
        format!("sharp {}", self.flow.settings.pressure.name())
    }

    /// Nothing to set: the quasi-steady fluid has no state.
    fn initialise(&mut self) -> Result<(), FluidError> {
        Ok(())
    }

    fn solve_step(
        &mut self,
        _dt: f64,
        positions: &[Vector2<f64>],
        forces: &[Vector2<f64>],
    ) -> Result<StepResult, FluidError> {
        let (layer, nodes) = self.layer(positions, forces)?;
        let out = self.flow.solve_sharp(&layer, &nodes).map_err(convert)?;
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
        Ok(())
    }

    fn rewind(&mut self) -> Result<(), FluidError> {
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

    /// Writes `dir/sharp_stokes.json`: the fluid has no state, so only what it was built
    /// for (its mesh), which [`FluidSolver::restore`] checks.
    fn checkpoint(&mut self, dir: &Path) -> Result<(), FluidError> {
        create_dir(dir)?;
        let path = dir.join(CHECKPOINT_FILE);
        std::fs::write(&path, self.mesh_tag())
            .map_err(|e| FluidError::Other(format!("{}: {e}", path.display())))
    }

    fn restore(&mut self, dir: &Path) -> Result<(), FluidError> {
        let path = dir.join(CHECKPOINT_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            FluidError::Other(format!(
                "{}: {e} (no checkpoint of the sharp fluid there)",
                path.display()
            ))
        })?;
        if text != self.mesh_tag() {
            return Err(FluidError::Other(format!(
                "{}: written for {text}, not for this case's {}",
                path.display(),
                self.mesh_tag()
            )));
        }
        Ok(())
    }

    fn write_fields(&mut self, dir: &Path, _step: usize, _t: f64) -> Result<(), FluidError> {
        Err(FluidError::Other(format!(
            "the sharp fluid writes no fields (into {}); set output.fields_every = 0",
            dir.display()
        )))
    }
}

#[cfg(test)]
mod tests;
