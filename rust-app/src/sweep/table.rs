//! A run's `summary.json` (docs/ARCHITECTURE.md, "Run directory") and the sweep's table,
//! `SWEEP_DIR/sweep.csv`: one row per run, the swept values then the summary fields.
//!
//! Columns: `run_id`, each swept dotted key (`capsule.capillary_number`, ...), then
//! [`SUMMARY_COLUMNS`] (`peak_pressure_pa, peak_time_s, single_phase_pressure_pa,
//! blocking_factor, area_drift, area_drift_max_abs, steps, mean_coupling_iterations,
//! wall_time_s`), `complete`, `error`. `area_drift` is the summary's `area_drift.final`
//! (`A(t_end)/A(0) − 1`; a plain number is taken as it is) and `area_drift_max_abs` its
//! `area_drift.max_abs`. A field the summary lacks or gives as `null` is an empty cell;
//! `error` is empty for a run that completed and otherwise says why
//! ([`super::RunFailure::reason`]).
//!
//! With `[uncertainty]` the coarse companions are not rows: each row gains, for the peak ΔP and
//! the blocking factor, the companion's value (`…_coarse`) and the two-level uncertainty
//! (`…_uncertainty`, [`super::uncertainty`]).

use super::jobs::{RunResult, RunStatus};
use super::uncertainty::{Uncertainty, UNCERTAIN_COLUMNS};
use super::{grid, SweepError};
use std::io::Write;
use std::path::Path;

/// The numeric summary fields copied into `sweep.csv`, in column order.
pub const SUMMARY_COLUMNS: [&str; 9] = [
    "peak_pressure_pa",
    "peak_time_s",
    "single_phase_pressure_pa",
    "blocking_factor",
    "area_drift",
    "area_drift_max_abs",
    "steps",
    "mean_coupling_iterations",
    "wall_time_s",
];

/// Where each column is in `summary.json`: JSON pointers, the first present one wins.
fn pointers(column: &str) -> Vec<String> {
    match column {
        "area_drift" => vec!["/area_drift/final".into(), "/area_drift".into()],
        "area_drift_max_abs" => vec!["/area_drift/max_abs".into()],
        other => vec![format!("/{other}")],
    }
}

/// What a run's `summary.json` says, as far as the sweep needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// `"complete": true` (the run reached `time.end`).
    pub complete: bool,
    /// The whole JSON object, for the columns of `sweep.csv`.
    pub fields: serde_json::Map<String, serde_json::Value>,
}

impl Summary {
    /// Read `summary.json`; `Ok(None)` if there is none, an error text if it is not a JSON
    /// object.
    pub fn read(path: &Path) -> Result<Option<Summary>, String> {
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
        };
        match serde_json::from_str::<serde_json::Value>(&text) {
            Ok(serde_json::Value::Object(fields)) => Ok(Some(Summary {
                complete: fields.get("complete") == Some(&serde_json::Value::Bool(true)),
                fields,
            })),
            Ok(_) => Err(format!("{} is not a JSON object", path.display())),
            Err(e) => Err(format!("{} is not valid JSON: {e}", path.display())),
        }
    }

    /// A numeric field, if present and a number.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.fields.get(key).and_then(serde_json::Value::as_f64)
    }

    /// The summary's own `error` message, if any.
    pub fn error(&self) -> Option<&str> {
        self.fields.get("error").and_then(serde_json::Value::as_str)
    }

    fn cell(&self, column: &str) -> String {
        let lookup = |pointer: &String| {
            let (first, rest) = pointer[1..].split_once('/').unwrap_or((&pointer[1..], ""));
            let value = self.fields.get(first)?;
            if rest.is_empty() {
                Some(value)
            } else {
                value.pointer(&format!("/{rest}"))
            }
        };
        match pointers(column).iter().find_map(lookup).cloned() {
            Some(serde_json::Value::Number(n)) => n.to_string(),
            Some(serde_json::Value::String(s)) => s,
            Some(serde_json::Value::Bool(b)) => b.to_string(),
            _ => String::new(),
        }
    }
}

/// Write `sweep.csv` for `results` (in grid order) with the swept `keys` as columns.
pub fn write_csv(
    path: &Path,
    keys: &[String],
    results: &[RunResult],
    uncertainty: Option<&Uncertainty>,
) -> Result<(), SweepError> {
    let io = |cause| SweepError::Io {
        path: path.to_path_buf(),
        action: "write the sweep table",
        cause,
    };
    let mut out = Vec::new();
    let mut header: Vec<String> = vec!["run_id".into()];
    header.extend(keys.iter().cloned());
    header.extend(SUMMARY_COLUMNS.iter().map(|c| c.to_string()));
    if uncertainty.is_some() {
        for column in UNCERTAIN_COLUMNS {
            header.push(format!("{column}_coarse"));
            header.push(format!("{column}_uncertainty"));
        }
    }
    header.extend(["complete".to_string(), "error".to_string()]);
    writeln!(out, "{}", csv_row(&header)).map_err(io)?;
    for result in results.iter().filter(|r| r.companion_of.is_none()) {
        let mut row = vec![result.id.clone()];
        row.extend(result.values.iter().map(|(_, v)| grid::value_label(v)));
        for column in SUMMARY_COLUMNS {
            row.push(
                result
                    .summary
                    .as_ref()
                    .map_or(String::new(), |s| s.cell(column)),
            );
        }
        if let Some(u) = uncertainty {
            let companion = results
                .iter()
                .find(|c| c.companion_of == Some(result.index));
            for column in UNCERTAIN_COLUMNS {
                let fine = result.summary.as_ref().and_then(|s| s.number(column));
                let coarse = companion
                    .and_then(|c| c.summary.as_ref())
                    .filter(|s| s.complete)
                    .and_then(|s| s.number(column));
                let text = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
                row.push(text(coarse));
                let ratio = companion.and_then(|c| u.ratio(result, c));
                row.push(text(match (fine, coarse, ratio) {
                    (Some(f), Some(c), Some(r)) => Some(u.uncertainty(f, c, r)),
                    _ => None,
                }));
            }
        }
        let complete = result.summary.as_ref().is_some_and(|s| s.complete)
            && !matches!(result.status, RunStatus::Failed(_));
        row.push(complete.to_string());
        row.push(match &result.status {
            RunStatus::Failed(failure) => failure.reason.clone(),
            _ => String::new(),
        });
        writeln!(out, "{}", csv_row(&row)).map_err(io)?;
    }
    std::fs::write(path, out).map_err(io)
}

/// One CSV line (RFC 4180 quoting: a cell with a comma, quote or line break is quoted, its
/// quotes doubled).
fn csv_row(cells: &[String]) -> String {
    cells
        .iter()
        .map(|cell| {
            if cell.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", cell.replace('"', "\"\""))
            } else {
                cell.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(",")
}
