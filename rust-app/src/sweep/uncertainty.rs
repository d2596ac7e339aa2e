//! An error bar on every row of a sweep (`[uncertainty]`, issue 10): each run gets a coarse
//! companion, the same case with `mesh.nx`, `mesh.ny` and every capsule's membrane segments
//! divided by `coarsen`, run by the same engine as `runs/<run-id>__coarse`. `sweep.csv` then
//! carries, for the peak ΔP and the blocking factor, the companion's value and Roache's
//! two-level grid convergence index of the run (Roache 1994; ASME V&V 20):
//!
//! ```text
//! U = F_s · |f − f_coarse| / (r^p − 1),    F_s = 3 (two levels),
//! ```
//!
//! with `r` the ratio of the two meshes' representative cell sizes `(L·Hs/(nx·ny))^½` (after
//! rounding the companion's cells), and `p` the order assumed (`order`, default 1: the point
//! force immersed boundary's, docs/STUDIES.md §3). Two levels cannot measure the order, so the
//! estimate is only as good as that assumption: where the errors of the directions cancel
//! (STUDIES §3, "The error by direction") a pair can look better than it is, and
//! `capsule converge` (three or more levels, an observed order) is the check of a chosen
//! setting. An absolute uncertainty, in the unit of its column.

use super::grid::set_dotted;
use super::{Run, SweepError};
use capsule_case::case::Case;
use std::path::Path;
use toml::{Table, Value};

/// The summary fields that get an uncertainty, in column order.
pub const UNCERTAIN_COLUMNS: [&str; 2] = ["peak_pressure_pa", "blocking_factor"];

/// The safety factor of a two-level GCI (Roache).
pub const SAFETY_FACTOR: f64 = 3.0;

/// `[uncertainty]` of a sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// The companion's cells and segments are the run's divided by this (in (1, 4]).
    pub coarsen: f64,
    /// The order `p` assumed (in (0, 4]).
    pub order: f64,
}

impl Uncertainty {
    /// From the `[uncertainty]` table: `coarsen` (default 2) and `order` (default 1); any other
    /// key, or a value out of range, is `(key, value, expected)`.
    pub fn from_table(table: &Table) -> Result<Self, (String, String, &'static str)> {
        let mut u = Uncertainty {
            coarsen: 2.0,
            order: 1.0,
        };
        for (key, value) in table {
            let number = match value {
                Value::Float(f) => Some(*f),
                Value::Integer(i) => Some(*i as f64),
                _ => None,
            };
            let full = format!("uncertainty.{key}");
            match key.as_str() {
                "coarsen" => match number {
                    Some(r) if r > 1.0 && r <= 4.0 => u.coarsen = r,
                    _ => {
                        return Err((full, value.to_string(), "a coarsening ratio in (1, 4]"));
                    }
                },
                "order" => match number {
                    Some(p) if p > 0.0 && p <= 4.0 => u.order = p,
                    _ => return Err((full, value.to_string(), "an order in (0, 4]")),
                },
                _ => {
                    return Err((
                        full,
                        value.to_string(),
                        "one of `coarsen`, `order` in `[uncertainty]`",
                    ))
                }
            }
        }
        Ok(u)
    }

    /// The coarse companion of `run`, at position `index` of the run list.
    pub fn companion(
        &self,
        run: &Run,
        index: usize,
        sweep_dir: &Path,
        sweep_path: &Path,
    ) -> Result<Run, SweepError> {
        let mut table: Table = toml::from_str(&run.case_text).expect("a run's case is TOML");
        let id = format!("{}__coarse", run.id);
        let coarse = |n: usize| Value::Integer(((n as f64 / self.coarsen).round() as i64).max(1));
        let mut keys = vec![
            ("mesh.nx".to_string(), coarse(run.case.mesh.nx)),
            ("mesh.ny".to_string(), coarse(run.case.mesh.ny)),
            (
                "name".to_string(),
                Value::String(format!("{}__coarse", run.case.name)),
            ),
        ];
        let single = run.case.capsules.len() == 1;
        for (k, c) in run.case.capsules.iter().enumerate() {
            let segments = ((c.points - 1) as f64 / self.coarsen).round() as i64;
            let key = if single {
                "capsule.points".to_string()
            } else {
                format!("capsule.{}.points", k + 1)
            };
            keys.push((key, Value::Integer(segments.max(1) + 1)));
        }
        for (key, value) in keys {
            set_dotted(&mut table, &key, value).expect("the run's case has these tables");
        }
        let case_text = toml::to_string(&table).expect("a TOML table serialises");
        let dir = sweep_dir.join("runs").join(&id);
        let case: Case = Case::from_str(&case_text, dir.join("case.toml")).map_err(|cause| {
            SweepError::Case {
                path: sweep_path.to_path_buf(),
                key: Some("uncertainty.coarsen".into()),
                run: id.clone(),
                cause: Box::new(cause),
            }
        })?;
        Ok(Run {
            index,
            companion_of: Some(run.index),
            id,
            dir,
            values: run.values.clone(),
            case_text,
            case,
        })
    }

    /// The ratio `r` of the representative cell sizes of a run and its companion, from the
    /// meshes their summaries ran on (`settings.mesh`).
    pub fn ratio(&self, fine: &super::RunResult, coarse: &super::RunResult) -> Option<f64> {
        let cells = |r: &super::RunResult| {
            let mesh = r.summary.as_ref()?.fields.get("settings")?.get("mesh")?;
            Some(mesh.get("nx")?.as_f64()? * mesh.get("ny")?.as_f64()?)
        };
        Some((cells(fine)? / cells(coarse)?).sqrt())
    }

    /// `F_s·|f − f_coarse|/(r^p − 1)`.
    pub fn uncertainty(&self, fine: f64, coarse: f64, ratio: f64) -> f64 {
        SAFETY_FACTOR * (fine - coarse).abs() / (ratio.powf(self.order) - 1.0)
    }
}
