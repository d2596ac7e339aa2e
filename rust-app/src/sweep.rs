//! Parameter sweeps as independent jobs (`capsule sweep`): the Fig. 4 and Fig. 5 studies of
//! the paper vary `Ca_s`, `ā = a/H0` and `α` around the Fig. 3 case and read the peak inlet
//! pressure and the blocking factor `f = ΔP_single-phase / max ΔP_capsule` of every run.
//!
//! A sweep file (TOML) names a base case and the case keys to vary:
//!
//! ```toml
//! name = "fig4"                      # optional; default: the file's stem
//! base = "../paper/fig3.toml"        # relative to the sweep file
//! fluid = "rust"                     # optional: "rust" (default) | "fenicsx" | "sharp"
//!
//! [grid]                             # dotted case keys → lists; their Cartesian product
//! "capsule.capillary_number" = [0.02, 0.04, 0.06, 0.1, 0.2]
//!
//! [set]                              # optional: dotted case keys set in every run
//! "time.end" = 1.0
//!
//! [slurm]                            # optional: the job array of `--engine slurm`
//! partition = "debug"                # also: time, cpus_per_task, mem, account,
//! time = "00:30:00"                  # extra = ["--qos=short"] (more #SBATCH lines)
//!
//! [uncertainty]                      # optional: a coarse companion of every run, and an
//! coarsen = 2.0                      # error bar on its peak ΔP and blocking factor
//! order = 1.0                        # ([`uncertainty`])
//! ```
//!
//! Each run is the base case with the dotted keys set ([`grid::set_dotted`]), validated as a
//! whole with [`Case::from_str`] (so a key outside the case schema, or a value out of its
//! range, is an error naming the sweep file and the key before anything runs), written to
//! `SWEEP_DIR/runs/<run-id>/case.toml` and run as its own process,
//! `capsule run case.toml --fluid F --out SWEEP_DIR/runs/<run-id> --quiet`
//! ([`jobs::run_sweep`]). The grid keys are taken in sorted order (the order of the run id
//! and of the `sweep.csv` columns); the last key varies fastest. Runs whose `summary.json`
//! says `"complete": true` for the same `case.toml` are not run again, so an interrupted sweep
//! resumes where it stopped. `SWEEP_DIR/sweep.csv` ([`table`]) gathers one row per run.
//!
//! Two engines run the runs: [`jobs`] (`--engine local`, `--jobs N` processes on this
//! machine) and [`slurm`] (`--engine slurm`: one Slurm job array, one task per run).

pub mod error;
pub mod grid;
pub mod jobs;
pub mod slurm;
pub mod table;
pub mod uncertainty;

pub use error::SweepError;
pub use grid::Axis;
pub use jobs::{run_sweep, RunFailure, RunResult, RunStatus, SweepEvent, SweepOptions};
pub use slurm::SlurmOptions;
pub use table::{write_csv, Summary, SUMMARY_COLUMNS};
pub use uncertainty::Uncertainty;

use capsule_case::case::Case;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The fluid solvers a sweep may ask `capsule run` for.
pub const FLUIDS: [&str; 3] = ["rust", "fenicsx", "sharp"];

/// A parsed sweep file: the base case and the keys to vary and to set.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// `name`, or the file's stem.
    pub name: String,
    /// The base case file, resolved against the sweep file's folder.
    pub base_path: PathBuf,
    /// The base case as written (TOML table).
    pub base: Table,
    /// `[grid]`, flattened to dotted keys, sorted.
    pub axes: Vec<Axis>,
    /// `[set]`, flattened to dotted keys, sorted.
    pub set: Vec<(String, Value)>,
    /// `fluid`, the `--fluid` of every run.
    pub fluid: String,
    /// `[slurm]`, the options of the job array (`--engine slurm`); empty without the table.
    pub slurm: SlurmOptions,
    /// `[uncertainty]`: a coarse companion of every run and the two-level error bars.
    pub uncertainty: Option<Uncertainty>,
}

/// The top-level keys of a sweep file, for serde to refuse any other (`deny_unknown_fields`);
/// their values are read from the table and checked one by one in [`Sweep::from_str`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct SweepKeys {
    base: Option<Value>,
    fluid: Option<Value>,
    grid: Option<Value>,
    name: Option<Value>,
    set: Option<Value>,
    slurm: Option<Value>,
    uncertainty: Option<Value>,
}

/// One run of a sweep: where it lives, its swept values and its case.
#[derive(Clone, Debug)]
pub struct Run {
    /// Position in the grid (row of `sweep.csv`); a companion's comes after every grid run's.
    pub index: usize,
    /// For the coarse companion of a run (`[uncertainty]`): that run's index.
    pub companion_of: Option<usize>,
    /// `capillary_number=0.02__radius_ratio=1.63`: the directory name under `runs/`.
    pub id: String,
    /// The run directory, `SWEEP_DIR/runs/<id>`.
    pub dir: PathBuf,
    /// The swept keys and this run's values, in the order of [`Sweep::axes`].
    pub values: Vec<(String, Value)>,
    /// The text of `case.toml`.
    pub case_text: String,
    /// The validated case.
    pub case: Case,
}

impl Run {
    /// `SWEEP_DIR/runs/<id>/case.toml`.
    pub fn case_path(&self) -> PathBuf {
        self.dir.join("case.toml")
    }
}

impl Sweep {
    /// Read a sweep file and its base case.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Sweep, SweepError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|cause| SweepError::Read {
            path: path.to_path_buf(),
            cause,
        })?;
        Sweep::from_str(&text, path)
    }

    /// Parse the text of a sweep file; `path` names it in messages, gives the default name
    /// and the folder `base` is relative to. Reads the base case.
    pub fn from_str(text: &str, path: impl AsRef<Path>) -> Result<Sweep, SweepError> {
        let path = path.as_ref();
        let invalid = |key: &str, value: String, expected: &str| SweepError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value,
            expected: expected.to_string(),
        };
        let mut top: Table = toml::from_str(text).map_err(|e| SweepError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim().to_string(),
        })?;
        // The keys of the file itself: an unknown one is refused by serde (a typo is never a
        // silently ignored setting); each value is checked below with its own message.
        if let Err(e) = toml::from_str::<SweepKeys>(text) {
            let message = e.message();
            let unknown = message
                .strip_prefix("unknown field `")
                .and_then(|rest| rest.split('`').next())
                .unwrap_or_default();
            return Err(invalid(
                unknown,
                top.get(unknown).map_or_else(String::new, |v| v.to_string()),
                &format!(
                    "one of the sweep keys `base`, `grid`, `set`, `name`, `fluid`, `slurm`, \
                     `uncertainty` (case keys go in `[grid]` or `[set]`); {}",
                    message.trim()
                ),
            ));
        }
        let slurm = match top.remove("slurm") {
            None => SlurmOptions::default(),
            Some(table @ Value::Table(_)) => SlurmOptions::from_table(table)
                .map_err(|e| invalid(&e.key, e.value, &e.expected))?,
            Some(other) => {
                return Err(invalid(
                    "slurm",
                    other.to_string(),
                    "a `[slurm]` table (partition, time, cpus_per_task, mem, account, extra)",
                ))
            }
        };
        let uncertainty = match top.remove("uncertainty") {
            None => None,
            Some(Value::Table(table)) => Some(
                Uncertainty::from_table(&table)
                    .map_err(|(key, value, expected)| invalid(&key, value, expected))?,
            ),
            Some(other) => {
                return Err(invalid(
                    "uncertainty",
                    other.to_string(),
                    "an `[uncertainty]` table (coarsen, order)",
                ))
            }
        };
        let base_file = match top.remove("base") {
            Some(Value::String(s)) if !s.trim().is_empty() => s,
            Some(other) => {
                return Err(invalid(
                    "base",
                    other.to_string(),
                    "the path of the base case file (a string, relative to the sweep file)",
                ))
            }
            None => {
                return Err(invalid(
                    "base",
                    "(missing)".into(),
                    "the path of the base case file, e.g. `base = \"../paper/fig3.toml\"`",
                ))
            }
        };
        let name = match top.remove("name") {
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into()),
            Some(Value::String(s))
                if !s.trim().is_empty() && !s.contains(['/', '\\']) && s != "." && s != ".." =>
            {
                s
            }
            Some(other) => {
                return Err(invalid(
                    "name",
                    other.to_string(),
                    "a non-empty name without path separators (it names the sweep directory)",
                ))
            }
        };
        let fluid = match top.remove("fluid") {
            None => "rust".to_string(),
            Some(Value::String(s)) if FLUIDS.contains(&s.as_str()) => s,
            Some(other) => {
                return Err(invalid(
                    "fluid",
                    other.to_string(),
                    "\"rust\", \"fenicsx\" or \"sharp\"",
                ))
            }
        };
        let axes = match top.remove("grid") {
            Some(Value::Table(grid)) => parse_axes(&grid, &invalid)?,
            Some(other) => {
                return Err(invalid(
                    "grid",
                    other.to_string(),
                    "a table of dotted case keys and lists of values",
                ))
            }
            None => {
                return Err(invalid(
                    "grid",
                    "(missing)".into(),
                    "a `[grid]` table, e.g. `\"capsule.capillary_number\" = [0.02, 0.06]`",
                ))
            }
        };
        let set = match top.remove("set") {
            None => Vec::new(),
            Some(Value::Table(set)) => grid::flatten(&set),
            Some(other) => {
                return Err(invalid(
                    "set",
                    other.to_string(),
                    "a table of dotted case keys and values",
                ))
            }
        };
        if let Some((key, _)) = set
            .iter()
            .find(|(key, _)| axes.iter().any(|axis| &axis.key == key))
        {
            return Err(invalid(
                &format!("set.\"{key}\""),
                "(also in [grid])".into(),
                "each case key in `[grid]` or in `[set]`, not both",
            ));
        }

        let folder = path.parent().unwrap_or_else(|| Path::new(""));
        let base_path = folder.join(&base_file);
        let base_text =
            std::fs::read_to_string(&base_path).map_err(|source| SweepError::Invalid {
                path: path.to_path_buf(),
                key: "base".into(),
                value: format!("{base_file:?}"),
                expected: format!(
                    "a readable case file (resolved to {}: {source})",
                    base_path.display()
                ),
            })?;
        // The base must be a valid case by itself: its own errors are then reported against
        // its own file and lines, not against a run.
        Case::from_str(&base_text, &base_path).map_err(|cause| SweepError::Base {
            path: path.to_path_buf(),
            cause: Box::new(cause),
        })?;
        let base: Table = toml::from_str(&base_text).expect("a validated case is a TOML table");
        Ok(Sweep {
            path: path.to_path_buf(),
            name,
            base_path,
            base,
            axes,
            set,
            fluid,
            slurm,
            uncertainty,
        })
    }

    /// Every run of the grid under `sweep_dir`, each case validated. Writes nothing.
    pub fn runs(&self, sweep_dir: &Path) -> Result<Vec<Run>, SweepError> {
        let labels = grid::axis_labels(&self.axes);
        let mut runs: Vec<Run> = Vec::new();
        for (index, combination) in grid::cartesian_product(&self.axes).into_iter().enumerate() {
            let values: Vec<(String, Value)> = self
                .axes
                .iter()
                .zip(&combination)
                .map(|(axis, &i)| (axis.key.clone(), axis.values[i].clone()))
                .collect();
            let id = grid::run_id(&labels, &values.iter().map(|(_, v)| v).collect::<Vec<_>>());
            if let Some(first) = runs.iter().find(|r| r.id == id) {
                return Err(SweepError::DuplicateRun {
                    path: self.path.clone(),
                    id,
                    first: first.index,
                    second: index,
                });
            }
            let dir = sweep_dir.join("runs").join(&id);
            let case_text = self.case_text(&id, &values)?;
            let case = Case::from_str(&case_text, dir.join("case.toml")).map_err(|cause| {
                let key = cause
                    .key()
                    .filter(|k| self.is_sweep_key(k))
                    .map(str::to_string);
                SweepError::Case {
                    path: self.path.clone(),
                    key,
                    run: id.clone(),
                    cause: Box::new(cause),
                }
            })?;
            runs.push(Run {
                index,
                companion_of: None,
                id,
                dir,
                values,
                case_text,
                case,
            });
        }
        if let Some(u) = &self.uncertainty {
            let companions = runs
                .iter()
                .map(|run| u.companion(run, runs.len() + run.index, sweep_dir, &self.path))
                .collect::<Result<Vec<_>, _>>()?;
            runs.extend(companions);
        }
        Ok(runs)
    }

    /// The sweep directory when `--out` is not given: `results/<name>`.
    pub fn default_dir(&self) -> PathBuf {
        PathBuf::from("results").join(&self.name)
    }

    fn is_sweep_key(&self, key: &str) -> bool {
        self.axes.iter().any(|a| a.key == key) || self.set.iter().any(|(k, _)| k == key)
    }

    /// The case of one run: the base, then `[set]`, then the run's grid values; named
    /// `<sweep name>__<run id>` unless the sweep sets `name` itself.
    fn case_text(&self, id: &str, values: &[(String, Value)]) -> Result<String, SweepError> {
        let mut case = self.base.clone();
        case.insert("name".into(), Value::String(format!("{}__{id}", self.name)));
        for (table, key, value) in self
            .set
            .iter()
            .map(|(k, v)| ("set", k, v))
            .chain(values.iter().map(|(k, v)| ("grid", k, v)))
        {
            grid::set_dotted(&mut case, key, value.clone()).map_err(|e| SweepError::KeyPath {
                path: self.path.clone(),
                table,
                key: key.clone(),
                reason: e,
            })?;
        }
        Ok(toml::to_string(&case).expect("a TOML table serialises"))
    }
}

fn parse_axes(
    grid: &Table,
    invalid: &impl Fn(&str, String, &str) -> SweepError,
) -> Result<Vec<Axis>, SweepError> {
    let mut axes = Vec::new();
    for (key, value) in grid::flatten(grid) {
        let dotted = format!("grid.\"{key}\"");
        let values = match value {
            Value::Array(values) if !values.is_empty() => values,
            other => {
                return Err(invalid(
                    &dotted,
                    other.to_string(),
                    "a non-empty list of the values the case key takes, e.g. [0.02, 0.06]",
                ))
            }
        };
        if let Some(bad) = values
            .iter()
            .find(|v| matches!(v, Value::Array(_) | Value::Table(_)))
        {
            return Err(invalid(
                &dotted,
                bad.to_string(),
                "a list of numbers, strings or booleans",
            ));
        }
        axes.push(Axis { key, values });
    }
    Ok(axes)
}
