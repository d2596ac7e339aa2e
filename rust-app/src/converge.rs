//! `capsule converge`: solution verification of a case. The case is run on a refinement
//! ladder — the mesh refined by a ratio `R` per level with the membrane points refined
//! alongside (`mesh.nx`, `mesh.ny`, the segments of `capsule.points` times `Rᵏ`, dt fixed;
//! or one direction only, [`Refine`]),
//! and optionally dt divided by `R` per level on the case's mesh — and every reported scalar
//! (peak ΔP, its time, the blocking factor, the final area drift, the single-phase ΔP) gets
//! its observed order, its Richardson extrapolate and its grid convergence index as an
//! uncertainty of the finest level ([`gci`]). The two ladders' uncertainties combine as the
//! root sum of squares (ASME V&V 20's numerical uncertainty), for the finest mesh at the
//! case's dt.
//!
//! With `--jitter N` ([`jitter`]) the case's mesh and its N neighbours across the channel
//! are run too, and every scalar gets its mean and standard deviation over them: the part of
//! the error that depends on where the membrane sits in its cells, which a ladder samples
//! once per level.
//!
//! Each level is a run directory `OUT/levels/<mesh_k | dt_k | jitter_k>/` with its
//! `case.toml`; a level
//! whose directory already holds the same `case.toml` and a complete `summary.json` is not
//! run again. The result is `OUT/convergence.json` and a printed table.

pub mod gci;
pub mod jitter;

use crate::fluids::{Fluid, FluidChoice, FluidSetupError};
use crate::run::{error_chain, prepare_run_dir, run_case, RunError, Summary};
use crate::sweep::grid::set_dotted;
use capsule_case::case::Case;
use gci::Verdict;
use serde::Serialize;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Which mesh directions the mesh ladder refines. The membrane points are refined with the
/// ladder in every case (they follow the finer spacing).
///
/// The directions' errors need not share a sign: on the coarse Fig. 3 scene the peak ΔP falls
/// as `ny` is refined (the membrane smeared over a few cells across the channel) and rises as
/// `nx` is (docs/STUDIES.md §3, "The error by direction"), so a ladder refining both sees
/// their difference, whose observed order can be anything. One direction at a time measures
/// each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Refine {
    /// `mesh.nx` and `mesh.ny` (the representative size `(L·Hs/(nx·ny))^½`).
    Both,
    /// `mesh.nx` only, along the channel (size `L/nx`).
    Nx,
    /// `mesh.ny` only, across it (size `Hs/ny`).
    Ny,
}

/// What to refine and how.
#[derive(Clone, Debug)]
pub struct Ladder {
    /// Mesh levels (≥ 1; the case itself is level 0).
    pub levels: usize,
    /// dt levels on the case's mesh (0: none; the case's dt is level 0).
    pub dt_levels: usize,
    /// Refinement ratio per level (> 1).
    pub ratio: f64,
    /// The mesh directions the mesh ladder refines.
    pub refine: Refine,
    /// Neighbouring meshes of the case for the grid-position spread (0: none;
    /// [`jitter`]).
    pub jitter: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum ConvergeError {
    #[error("--{name} {value}: expected {expected}")]
    Option {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error("{}: {message}", path.display())]
    Case { path: PathBuf, message: String },
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("level {level}: {cause}")]
    Setup {
        level: String,
        cause: FluidSetupError,
    },
    #[error("level {level} stopped ({}): {}", dir.display(), error_chain(cause))]
    Run {
        level: String,
        dir: PathBuf,
        cause: RunError,
    },
}

/// One level of a ladder.
#[derive(Clone, Debug, Serialize)]
pub struct Level {
    pub name: String,
    pub dir: PathBuf,
    pub nx: usize,
    pub ny: usize,
    pub points: Option<usize>,
    pub dt_s: f64,
    /// Representative size (m) for the mesh ladder: the cell size `(L·Hs/(nx·ny))^½`, or
    /// `L/nx`, `Hs/ny` for a ladder of one direction ([`Refine`]); dt (s) for the dt ladder.
    pub h: f64,
    #[serde(skip)]
    case_text: String,
}

impl Level {
    /// The level's case file, as it is written into its directory before it runs.
    pub fn case_text(&self) -> &str {
        &self.case_text
    }
}

/// The scalars a level reports, by name.
pub const SCALARS: [&str; 5] = [
    "peak_pressure_pa",
    "peak_time_s",
    "blocking_factor",
    "area_drift_final",
    "single_phase_pressure_pa",
];

/// Every reported scalar's values over a list of runs.
pub type ScalarSummaries = Vec<(&'static str, Vec<Option<f64>>)>;

fn scalar_values(summaries: &[Summary]) -> ScalarSummaries {
    SCALARS
        .iter()
        .map(|&name| (name, summaries.iter().map(|s| scalar(s, name)).collect()))
        .collect()
}

fn scalar(summary: &Summary, name: &str) -> Option<f64> {
    match name {
        "peak_pressure_pa" => summary.peak_pressure_pa,
        "peak_time_s" => summary.peak_time_s,
        "blocking_factor" => summary.blocking_factor,
        "area_drift_final" => summary.capsule_area_drift(),
        "single_phase_pressure_pa" => summary.single_phase_pressure_pa,
        _ => None,
    }
}

/// One scalar over one ladder.
#[derive(Clone, Debug, Serialize)]
pub struct ScalarReport {
    pub name: &'static str,
    /// Coarse to fine... in the order of the ladder's levels (level 0, the case, first).
    pub values: Vec<Option<f64>>,
    #[serde(flatten)]
    pub verdict: Verdict,
}

/// One ladder: its levels and its scalars.
#[derive(Clone, Debug, Serialize)]
pub struct LadderReport {
    /// `mesh` or `dt`.
    pub kind: &'static str,
    pub ratio: f64,
    /// The directions a mesh ladder refines (`None` for the dt ladder).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refine: Option<Refine>,
    pub levels: Vec<Level>,
    pub scalars: Vec<ScalarReport>,
}

/// The finest mesh level's value with the combined uncertainty of both ladders (for the peak
/// time, half the finest level's dt — the resolution of a time found on the step grid — is
/// added in quadrature).
#[derive(Clone, Debug, Serialize)]
pub struct Combined {
    pub name: &'static str,
    pub value: Option<f64>,
    /// `√(U_mesh² + U_dt²)` where both are known; `None` if a ladder gave no estimate.
    pub uncertainty: Option<f64>,
}

/// `convergence.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    pub source: PathBuf,
    pub fluid: String,
    pub ladders: Vec<LadderReport>,
    pub combined: Vec<Combined>,
    /// The grid-position spread of the case's mesh (`--jitter`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jitter: Option<jitter::SpreadReport>,
}

fn integer(n: usize) -> Value {
    Value::Integer(n as i64)
}

/// The case file as a TOML table, the base every level's keys are set on.
fn base_table(case: &Case) -> Result<Table, ConvergeError> {
    let text = std::fs::read_to_string(&case.source).map_err(|e| ConvergeError::Io {
        path: case.source.clone(),
        message: e.to_string(),
    })?;
    toml::from_str(&text).map_err(|e| ConvergeError::Case {
        path: case.source.clone(),
        message: e.to_string(),
    })
}

/// The level `name` (directory `out/levels/name`): the case with `keys` set, checked.
fn level_case(
    case: &Case,
    base: &Table,
    out: &Path,
    name: String,
    keys: Vec<(String, Value)>,
) -> Result<Level, ConvergeError> {
    let mut table = base.clone();
    for (key, value) in keys {
        set_dotted(&mut table, &key, value).map_err(|e| ConvergeError::Case {
            path: case.source.clone(),
            message: e.to_string(),
        })?;
    }
    let case_text = toml::to_string(&table).expect("a TOML table serialises");
    let dir = out.join("levels").join(&name);
    let level_case =
        Case::from_str(&case_text, dir.join("case.toml")).map_err(|e| ConvergeError::Case {
            path: dir.join("case.toml"),
            message: e.to_string(),
        })?;
    Ok(Level {
        h: 0.0,
        nx: level_case.mesh.nx,
        ny: level_case.mesh.ny,
        points: level_case.capsules.first().map(|c| c.points),
        dt_s: level_case.time.dt,
        name,
        dir,
        case_text,
    })
}

/// The keys that put the case on `nx × ny` cells with every capsule's segments times `f`
/// (`capsule.N.points` of a [[capsule]] array, numbered from 1 as `capsule check` does).
fn mesh_keys(case: &Case, nx: usize, ny: usize, f: f64) -> Vec<(String, Value)> {
    let mut keys = vec![
        ("mesh.nx".to_string(), integer(nx)),
        ("mesh.ny".to_string(), integer(ny)),
    ];
    let single = case.capsules.len() == 1;
    for (n, c) in case.capsules.iter().enumerate() {
        let segments = ((c.points - 1) as f64 * f).round() as usize;
        let key = if single {
            "capsule.points".to_string()
        } else {
            format!("capsule.{}.points", n + 1)
        };
        keys.push((key, integer(segments + 1)));
    }
    keys
}

/// The level cases of the ladders (mesh first), without running anything.
pub fn levels(
    case: &Case,
    ladder: &Ladder,
    out: &Path,
) -> Result<Vec<(bool, Vec<Level>)>, ConvergeError> {
    let bad = |name, value: String, expected| ConvergeError::Option {
        name,
        value,
        expected,
    };
    if !(ladder.ratio > 1.0 && ladder.ratio <= 4.0) {
        return Err(bad(
            "ratio",
            ladder.ratio.to_string(),
            "a refinement ratio in (1, 4]",
        ));
    }
    if !(1..=6).contains(&ladder.levels) {
        return Err(bad(
            "levels",
            ladder.levels.to_string(),
            "1 to 6 mesh levels",
        ));
    }
    if ladder.jitter > jitter::MAX_NEIGHBOURS {
        return Err(bad(
            "jitter",
            ladder.jitter.to_string(),
            "0 to 8 neighbouring meshes",
        ));
    }
    if ladder.dt_levels > 6 {
        return Err(bad(
            "dt-levels",
            ladder.dt_levels.to_string(),
            "0 to 6 dt levels",
        ));
    }
    let base = base_table(case)?;
    let area = case.channel.length * case.channel.hs;
    let make = |name: String, keys: Vec<(String, Value)>| level_case(case, &base, out, name, keys);
    let mut mesh = Vec::new();
    for k in 0..ladder.levels {
        let f = ladder.ratio.powi(k as i32);
        let (fx, fy) = match ladder.refine {
            Refine::Both => (f, f),
            Refine::Nx => (f, 1.0),
            Refine::Ny => (1.0, f),
        };
        let keys = mesh_keys(
            case,
            (case.mesh.nx as f64 * fx).round() as usize,
            (case.mesh.ny as f64 * fy).round() as usize,
            f,
        );
        let mut level = make(format!("mesh_{k}"), keys)?;
        level.h = match ladder.refine {
            Refine::Both => (area / (level.nx * level.ny) as f64).sqrt(),
            Refine::Nx => case.channel.length / level.nx as f64,
            Refine::Ny => case.channel.hs / level.ny as f64,
        };
        mesh.push(level);
    }
    let mut ladders = vec![(true, mesh)];
    if ladder.dt_levels > 0 {
        let mut dt = Vec::new();
        for k in 0..ladder.dt_levels {
            let value = case.time.dt / ladder.ratio.powi(k as i32);
            let mut level = make(
                format!("dt_{k}"),
                vec![("time.dt".to_string(), Value::Float(value))],
            )?;
            level.h = level.dt_s;
            dt.push(level);
        }
        ladders.push((false, dt));
    }
    Ok(ladders)
}

/// The case's mesh (the mesh ladder's level 0, reused) and its `ladder.jitter` neighbours
/// across the channel: `ny + k` cells, `nx` and the segments times `(ny + k)/ny`.
pub fn jitter_levels(
    case: &Case,
    ladder: &Ladder,
    out: &Path,
) -> Result<Vec<Level>, ConvergeError> {
    let base = base_table(case)?;
    let (nx, ny) = (case.mesh.nx, case.mesh.ny);
    let mut levels = vec![level_case(
        case,
        &base,
        out,
        "mesh_0".into(),
        mesh_keys(case, nx, ny, 1.0),
    )?];
    for k in 1..=ladder.jitter {
        let f = (ny + k) as f64 / ny as f64;
        let keys = mesh_keys(case, (nx as f64 * f).round() as usize, ny + k, f);
        levels.push(level_case(case, &base, out, format!("jitter_{k}"), keys)?);
    }
    let area = case.channel.length * case.channel.hs;
    for level in &mut levels {
        level.h = (area / (level.nx * level.ny) as f64).sqrt();
    }
    Ok(levels)
}

/// Run one level unless its directory already holds it, complete.
fn run_level(
    level: &Level,
    choice: &FluidChoice,
    progress: bool,
) -> Result<Summary, ConvergeError> {
    let io = |path: &Path, e: std::io::Error| ConvergeError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let case_path = level.dir.join("case.toml");
    let same_case = std::fs::read_to_string(&case_path).is_ok_and(|t| t == level.case_text);
    if same_case {
        if let Ok(Some(s)) = Summary::read(&level.dir) {
            if s.complete {
                return Ok(s);
            }
        }
    }
    let run_err = |cause| ConvergeError::Run {
        level: level.name.clone(),
        dir: level.dir.clone(),
        cause,
    };
    std::fs::create_dir_all(&level.dir).map_err(|e| io(&level.dir, e))?;
    prepare_run_dir(&level.dir, true).map_err(run_err)?;
    std::fs::write(&case_path, &level.case_text).map_err(|e| io(&case_path, e))?;
    let case = Case::from_file(&case_path).map_err(|e| ConvergeError::Case {
        path: case_path.clone(),
        message: e.to_string(),
    })?;
    let mut fluid =
        Fluid::open(&case, &level.dir, choice).map_err(|cause| ConvergeError::Setup {
            level: level.name.clone(),
            cause,
        })?;
    if progress {
        eprintln!(
            "capsule converge: level {} ({}×{}, {} points, dt = {:e} s)",
            level.name,
            level.nx,
            level.ny,
            level.points.map_or("no".into(), |p| p.to_string()),
            level.dt_s
        );
    }
    let summary = run_case(&case, fluid.solver(), &level.dir, progress).map_err(run_err)?;
    fluid.close().map_err(|source| {
        run_err(RunError::Fluid {
            context: "closing the fluid".into(),
            source,
        })
    })?;
    Ok(summary)
}

/// Run the ladders of `case` into `out` and estimate every scalar's uncertainty.
pub fn converge(
    case: &Case,
    ladder: &Ladder,
    choice: &FluidChoice,
    out: &Path,
    progress: bool,
) -> Result<Report, ConvergeError> {
    let plan = levels(case, ladder, out)?;
    let mut ladders = Vec::new();
    for (is_mesh, levels) in plan {
        let summaries = levels
            .iter()
            .map(|l| run_level(l, choice, progress))
            .collect::<Result<Vec<_>, _>>()?;
        let scalars = scalar_values(&summaries)
            .into_iter()
            .map(|(name, values)| {
                let pairs: Vec<(f64, Option<f64>)> = levels
                    .iter()
                    .map(|l| l.h)
                    .zip(values.iter().copied())
                    .collect();
                ScalarReport {
                    name,
                    verdict: gci::verdict(&pairs),
                    values,
                }
            })
            .collect();
        ladders.push(LadderReport {
            kind: if is_mesh { "mesh" } else { "dt" },
            ratio: ladder.ratio,
            refine: is_mesh.then_some(ladder.refine),
            levels,
            scalars,
        });
    }
    let combined = combine(&ladders);
    let jitter = if ladder.jitter > 0 {
        let levels = jitter_levels(case, ladder, out)?;
        let summaries = levels
            .iter()
            .map(|l| run_level(l, choice, progress))
            .collect::<Result<Vec<_>, _>>()?;
        Some(jitter::SpreadReport::new(levels, scalar_values(&summaries)))
    } else {
        None
    };
    let fluid = choice.kind.name().to_string();
    Ok(Report {
        case: case.name.clone(),
        source: case.source.clone(),
        fluid,
        ladders,
        combined,
        jitter,
    })
}

fn combine(ladders: &[LadderReport]) -> Vec<Combined> {
    let uncertainty = |s: &ScalarReport| match s.verdict {
        Verdict::Converging { uncertainty, .. } => Some(uncertainty),
        Verdict::Unchanged => Some(0.0),
        _ => None,
    };
    let finest_dt = ladders
        .iter()
        .flat_map(|l| l.levels.iter().map(|v| v.dt_s))
        .fold(f64::INFINITY, f64::min);
    SCALARS
        .iter()
        .enumerate()
        .map(|(k, &name)| {
            let mesh = &ladders[0].scalars[k];
            let value = mesh.values.last().copied().flatten();
            let mut parts: Option<Vec<f64>> =
                ladders.iter().map(|l| uncertainty(&l.scalars[k])).collect();
            if name == "peak_time_s" {
                if let Some(p) = parts.as_mut() {
                    p.push(0.5 * finest_dt);
                }
            }
            Combined {
                name,
                value: value.filter(|_| parts.is_some() || mesh.values.iter().all(Option::is_some)),
                uncertainty: parts.map(|u| u.iter().map(|u| u * u).sum::<f64>().sqrt()),
            }
        })
        .collect()
}

impl Report {
    /// The printed table.
    pub fn table(&self) -> String {
        let mut out = format!(
            "capsule converge: {} ({}, {} fluid)\n",
            self.case,
            self.source.display(),
            self.fluid
        );
        for l in &self.ladders {
            let levels: Vec<String> = l
                .levels
                .iter()
                .map(|v| match l.kind {
                    "mesh" => format!(
                        "{}×{}{}",
                        v.nx,
                        v.ny,
                        v.points.map_or(String::new(), |p| format!("/{p}"))
                    ),
                    _ => format!("dt {:e}", v.dt_s),
                })
                .collect();
            let what = match l.refine {
                Some(Refine::Nx) => " of nx only",
                Some(Refine::Ny) => " of ny only",
                _ => "",
            };
            out += &format!(
                "{} ladder{what} (ratio {}): {}\n",
                l.kind,
                l.ratio,
                levels.join(", ")
            );
            out += &format!(
                "  {:<26} {:<44} {:>6} {:>15} {:>12}\n",
                "quantity", "values, level 0 → finest", "order", "extrapolated", "GCI (fine)"
            );
            for s in &l.scalars {
                let values: Vec<String> = s
                    .values
                    .iter()
                    .map(|v| v.map_or("-".into(), |v| format!("{v:.6e}")))
                    .collect();
                let (order, extrapolated, gci) = match &s.verdict {
                    Verdict::Converging {
                        observed_order,
                        extrapolated,
                        gci_fine,
                        ..
                    } => (
                        format!("{observed_order:.2}"),
                        format!("{extrapolated:.8e}"),
                        format!("{:.3} %", 100.0 * gci_fine),
                    ),
                    Verdict::Oscillating => {
                        ("-".into(), "-".into(), "oscillating: no estimate".into())
                    }
                    Verdict::Unchanged => ("-".into(), "-".into(), "unchanged".into()),
                    Verdict::OrderOutOfRange { observed_order } => (
                        observed_order.map_or("?".into(), |p| format!("{p:.2}")),
                        "-".into(),
                        format!(
                            "order outside [{}, {}]: not asymptotic, no estimate",
                            gci::SANE_ORDER.0,
                            gci::SANE_ORDER.1
                        ),
                    ),
                    Verdict::NotEnoughLevels => ("-".into(), "-".into(), "needs 3 levels".into()),
                };
                out += &format!(
                    "  {:<26} {:<44} {:>6} {:>15} {:>12}\n",
                    s.name,
                    values.join(" "),
                    order,
                    extrapolated,
                    gci
                );
            }
        }
        out += "finest mesh at the case's dt, with the combined uncertainty:\n";
        for c in &self.combined {
            let value = c.value.map_or("-".into(), |v| format!("{v:.8e}"));
            let u = c
                .uncertainty
                .map_or("no estimate".into(), |u| format!("± {u:.2e}"));
            out += &format!("  {:<26} {value} {u}\n", c.name);
        }
        if let Some(j) = &self.jitter {
            out += &j.table();
        }
        out
    }
}
