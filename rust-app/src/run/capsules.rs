//! The capsules of a run: the global `timeseries.csv` columns of all of them together
//! ([`Totals`]), each capsule's area correction and the crossing check after a step
//! ([`after_step`]), and the per-capsule outputs: the columns each capsule adds to
//! `timeseries.csv` (centroid x and y, front, rear, area, perimeter, largest tension; written
//! with several capsules or in the full channel, [`per_capsule_columns`]) and its entry in
//! `summary.json` `capsules` (the same at the last step, its area drift, its largest tension,
//! and the peak of the inlet pressure `ΔP` during each of its passages through each throat).
//! Each ring measures the whole capsule ([`capsule_membrane::Ring`]: the half ring with its
//! mirror image, centroid on the axis; the closed ring of the full channel as it is).
//!
//! **Passages.** The throats are the local minima of the wall height `H(x)` (Eq. 1: one, at
//! `x = L/2`; a straight channel, β = 1, has none). A capsule is *passing* a throat `x_t`
//! while `rear ≤ x_t ≤ front`; the passage's peak is the largest global `ΔP` over the steps
//! of that window past the start-up exclusion (`startup_excluded_until_s`, as for the global
//! peak). A passage still under way when the run stops has `left_t_s` null.

use super::summary::{AreaDrift, Summary};
use super::RunError;
use capsule_case::case::Case;
use capsule_case::channel::Domain;
use capsule_membrane::{front_x, rear_x, MembraneSet};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// One capsule's measures at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapsuleRow {
    pub centroid_x: f64,
    /// 0 on the half ring (its centroid is on the axis).
    pub centroid_y: f64,
    pub front_x: f64,
    pub rear_x: f64,
    pub area: f64,
    pub perimeter: f64,
    pub max_tension: f64,
}

/// Every capsule's measures at positions `x` (the set's rings in order).
pub fn measure(set: &MembraneSet, x: &[Vector2<f64>]) -> Vec<CapsuleRow> {
    set.rings
        .iter()
        .zip(set.split(x))
        .map(|(m, xr)| {
            let c = m.centroid(xr);
            CapsuleRow {
                centroid_x: c.x,
                centroid_y: c.y,
                front_x: front_x(xr),
                rear_x: rear_x(xr),
                area: m.area(xr),
                perimeter: m.perimeter(xr),
                max_tension: m.max_tension(xr),
            }
        })
        .collect()
}

/// Whether `timeseries.csv` carries the per-capsule columns: with several capsules, and in
/// the full channel (the centroid's `y`); one capsule in the half channel keeps the global
/// columns only, as before there were several.
pub fn per_capsule_columns(case: &Case) -> bool {
    case.capsules.len() > 1 || case.resolved_domain().0 == Domain::Full
}

/// The global `timeseries.csv` columns: all the capsules together (with one, its own
/// numbers, bit for bit as before there were several).
pub struct Totals {
    /// Summed areas and perimeters (m², m).
    pub area: f64,
    pub perimeter: f64,
    /// The foremost front, the rearmost rear (m), the largest tension (Pa).
    pub front_x: f64,
    pub rear_x: f64,
    pub max_tension: f64,
}

impl Totals {
    pub fn of(rows: &[CapsuleRow]) -> Totals {
        let sum = |f: fn(&CapsuleRow) -> f64| match rows {
            [one] => f(one),
            _ => rows.iter().map(f).sum(),
        };
        let max = |f: fn(&CapsuleRow) -> f64| rows.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        Totals {
            area: sum(|r| r.area),
            perimeter: sum(|r| r.perimeter),
            front_x: max(|r| r.front_x),
            rear_x: rows.iter().map(|r| r.rear_x).fold(f64::INFINITY, f64::min),
            max_tension: max(|r| r.max_tension),
        }
    }
}

/// After an accepted step at positions `x`: each capsule's optional area correction (to its
/// own area at t = 0), then the crossing check (docs/PHYSICS.md §10), a named error.
pub fn after_step(
    case: &Case,
    membrane: &MembraneSet,
    x: &mut [Vector2<f64>],
    summaries: &[CapsuleSummary],
    step: usize,
    t: f64,
) -> Result<(), RunError> {
    let rings = membrane.rings.iter().zip(membrane.ranges());
    for ((c, (ring, range)), s) in case.capsules.iter().zip(rings).zip(summaries) {
        if c.area_correction {
            let corrected = ring
                .try_correct_area(&x[range.clone()], s.initial_area_m2)
                .map_err(|source| RunError::Membrane { step, t, source })?;
            x[range].copy_from_slice(&corrected);
        }
    }
    match membrane.crossing(x) {
        Some((a, b, point)) => Err(RunError::Crossed {
            step,
            t,
            first: a + 1,
            second: b + 1,
            point: [point.x, point.y],
        }),
        None => Ok(()),
    }
}

/// A summary restored from a checkpoint written before summaries had per-capsule entries:
/// the one capsule's entry from its state now and the area at t = 0 the checkpoint kept
/// (`area0`); several capsules without entries cannot be restored.
pub fn complete_summaries(
    summary: &mut Summary,
    membrane: &MembraneSet,
    x: &[Vector2<f64>],
    area0: f64,
) -> Result<(), String> {
    if summary.capsules.len() == membrane.rings.len() {
        return Ok(());
    }
    let rows = measure(membrane, x);
    if rows.len() != 1 {
        return Err(format!(
            "its summary has {} per-capsule entries for the case's {} capsules",
            summary.capsules.len(),
            rows.len()
        ));
    }
    summary.capsules = CapsuleSummary::initial(&rows);
    summary.capsules[0].initial_area_m2 = area0;
    Ok(())
}

/// The `timeseries.csv` columns of `count` capsules (k from 1), after the global ones.
pub fn header(count: usize) -> String {
    (1..=count)
        .map(|k| {
            format!(
                ",c{k}_centroid_x_m,c{k}_centroid_y_m,c{k}_front_x_m,c{k}_rear_x_m,c{k}_area_m2,\
                 c{k}_perimeter_m,c{k}_max_tension_pa"
            )
        })
        .collect()
}

/// The values of [`header`]'s columns.
pub fn csv(rows: &[CapsuleRow]) -> String {
    rows.iter()
        .map(|r| {
            format!(
                ",{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                r.centroid_x, r.centroid_y, r.front_x, r.rear_x, r.area, r.perimeter, r.max_tension
            )
        })
        .collect()
}

/// A capsule's passage through a throat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Passage {
    /// The throat (m).
    pub throat_x_m: f64,
    /// First step time with `rear ≤ x_t ≤ front` (s).
    pub entered_t_s: f64,
    /// The first step time after it with the throat outside `[rear, front]`, once the
    /// capsule has left (s); null while under way.
    pub left_t_s: Option<f64>,
    /// The largest `ΔP` (Pa) in the window past the start-up exclusion, and when.
    pub peak_pressure_pa: Option<f64>,
    pub peak_time_s: Option<f64>,
}

/// `summary.json` `capsules[k]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CapsuleSummary {
    /// 1-based, the order of the case's capsules.
    pub capsule: usize,
    /// Area at t = 0 (m²).
    pub initial_area_m2: f64,
    /// At the last accepted step (m, m², m).
    pub centroid_x_m: f64,
    /// 0 in the half channel (absent from summaries written before the full channel's rings).
    #[serde(default)]
    pub centroid_y_m: f64,
    pub front_x_m: f64,
    pub rear_x_m: f64,
    pub area_m2: f64,
    pub perimeter_m: f64,
    /// `A(t)/A(0) − 1` of this capsule.
    pub area_drift: AreaDrift,
    /// Largest segment tension over the run (Pa).
    pub max_tension_pa: f64,
    pub passages: Vec<Passage>,
}

impl CapsuleSummary {
    /// The entries of the capsules at t = 0.
    pub fn initial(rows: &[CapsuleRow]) -> Vec<CapsuleSummary> {
        rows.iter()
            .enumerate()
            .map(|(k, r)| CapsuleSummary {
                capsule: k + 1,
                initial_area_m2: r.area,
                centroid_x_m: r.centroid_x,
                centroid_y_m: r.centroid_y,
                front_x_m: r.front_x,
                rear_x_m: r.rear_x,
                area_m2: r.area,
                perimeter_m: r.perimeter,
                area_drift: AreaDrift::default(),
                max_tension_pa: r.max_tension,
                passages: Vec::new(),
            })
            .collect()
    }

    /// Take the state of an accepted step at time `t` with inlet pressure `p`; `counted`:
    /// `t` is past the start-up exclusion.
    pub fn record(&mut self, r: &CapsuleRow, throats: &[f64], t: f64, p: f64, counted: bool) {
        self.centroid_x_m = r.centroid_x;
        self.centroid_y_m = r.centroid_y;
        self.front_x_m = r.front_x;
        self.rear_x_m = r.rear_x;
        self.area_m2 = r.area;
        self.perimeter_m = r.perimeter;
        self.area_drift.record(r.area, self.initial_area_m2);
        self.max_tension_pa = self.max_tension_pa.max(r.max_tension);
        for &xt in throats {
            let inside = r.rear_x <= xt && xt <= r.front_x;
            let open = self
                .passages
                .iter_mut()
                .rev()
                .find(|q| q.throat_x_m == xt && q.left_t_s.is_none());
            match (inside, open) {
                (true, Some(q)) => q.take(t, p, counted),
                (true, None) => {
                    let mut q = Passage {
                        throat_x_m: xt,
                        entered_t_s: t,
                        left_t_s: None,
                        peak_pressure_pa: None,
                        peak_time_s: None,
                    };
                    q.take(t, p, counted);
                    self.passages.push(q);
                }
                (false, Some(q)) => q.left_t_s = Some(t),
                (false, None) => {}
            }
        }
    }
}

impl Passage {
    fn take(&mut self, t: f64, p: f64, counted: bool) {
        if counted && !matches!(self.peak_pressure_pa, Some(peak) if p <= peak) {
            self.peak_pressure_pa = Some(p);
            self.peak_time_s = Some(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_passage_opens_when_the_throat_is_inside_and_closes_after_with_its_peak() {
        let row = |rear: f64, front: f64| CapsuleRow {
            centroid_x: 0.5 * (rear + front),
            centroid_y: 0.0,
            front_x: front,
            rear_x: rear,
            area: 1.0,
            perimeter: 1.0,
            max_tension: 0.0,
        };
        let mut s = CapsuleSummary::initial(&[row(0.0, 1.0)]).remove(0);
        let xt = [2.0];
        s.record(&row(0.5, 1.5), &xt, 0.1, 5.0, true);
        assert!(s.passages.is_empty());
        s.record(&row(1.5, 2.5), &xt, 0.2, 7.0, false); // in the start-up: not counted
        s.record(&row(1.6, 2.6), &xt, 0.3, 6.0, true);
        s.record(&row(1.7, 2.7), &xt, 0.4, 6.5, true);
        s.record(&row(2.1, 3.1), &xt, 0.5, 9.0, true);
        assert_eq!(s.passages.len(), 1);
        let q = &s.passages[0];
        assert_eq!((q.entered_t_s, q.left_t_s), (0.2, Some(0.5)));
        assert_eq!((q.peak_pressure_pa, q.peak_time_s), (Some(6.5), Some(0.4)));
    }
}
