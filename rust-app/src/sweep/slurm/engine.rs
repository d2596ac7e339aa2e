//! Submitting a sweep as a Slurm job array, its status and its table.
//!
//! `SWEEP_DIR/slurm/submissions.json` records every submission: the array job id, its
//! script and the run ids in task order (task `i` ran the `i`-th). The state of a run
//! ([`RunState`]) comes from its directory first (a complete `summary.json` for this very
//! `case.toml` is `done`, whatever Slurm says), then from Slurm for its latest task
//! ([`super::queue`]: queued or running), then from what the task left in the directory
//! (`slurm_task.log`: the SIGTERM of `scancel` or of the time limit, the exit code; the
//! summary's own error) when the task has ended.
//!
//! [`submit`] hands Slurm every run that is neither done nor queued nor running: the failed
//! and cancelled ones again (each named with why), those never submitted. It writes the
//! script, asks `sbatch --test-only` whether the cluster accepts the options (a refusal is an
//! error naming them: nothing is submitted, no run directory is touched), prepares the run
//! directories as the local engine does, then submits with `sbatch`.

use super::queue::{self, task_label, TaskId, TaskState};
use super::script::{render, script_name, ScriptSpec};
use super::SlurmOptions;
use crate::sweep::jobs::{already_complete, outcome, prepare, tail, STDERR_TAIL_LINES};
use crate::sweep::{write_csv, Run, RunFailure, RunResult, RunStatus, Summary, Sweep, SweepError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The record of the submissions, under the sweep directory.
pub const RECORD: &str = "slurm/submissions.json";
/// What a task writes into its run directory (see [`super::script`]).
pub const TASK_LOG: &str = "slurm_task.log";

/// One `sbatch` of the engine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    /// The array job id.
    pub job: String,
    /// The script, relative to the sweep directory.
    pub script: String,
    /// The run ids, in task order.
    pub runs: Vec<String>,
}

/// Where a run stands.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// A complete summary for this case.
    Done(Summary),
    /// Its task is queued.
    Pending(TaskId),
    /// Its task is running.
    Running(TaskId),
    /// Its task ended without a complete summary (or the case changed since it ran).
    Failed {
        task: Option<TaskId>,
        reason: String,
        /// Cancelled (`scancel`, or the SIGTERM of the time limit where Slurm no longer says).
        cancelled: bool,
        summary: Option<Summary>,
    },
    /// Never handed to Slurm.
    NotSubmitted,
}

impl RunState {
    /// `done`, `pending`, `running`, `failed`, `cancelled`, `not submitted`.
    pub fn word(&self) -> &'static str {
        match self {
            RunState::Done(_) => "done",
            RunState::Pending(_) => "pending",
            RunState::Running(_) => "running",
            RunState::Failed {
                cancelled: true, ..
            } => "cancelled",
            RunState::Failed { .. } => "failed",
            RunState::NotSubmitted => "not submitted",
        }
    }

    /// Queued or running: its task has not ended.
    pub fn is_active(&self) -> bool {
        matches!(self, RunState::Pending(_) | RunState::Running(_))
    }
}

/// A sweep's engine-level failure.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error(transparent)]
    Sweep(#[from] SweepError),
    #[error("asking Slurm: {0}")]
    Queue(#[from] queue::QueueError),
    /// `sbatch` refused the job (at `--test-only`: nothing was submitted).
    #[error("{}: sbatch{} refuses the job array (its options: {options}; nothing submitted): {message}", sweep.display(), if *test_only { " --test-only" } else { "" })]
    Refused {
        sweep: PathBuf,
        test_only: bool,
        options: String,
        message: String,
    },
    #[error("{}: {message}", path.display())]
    Record { path: PathBuf, message: String },
}

/// Settings of [`submit`].
#[derive(Clone, Debug)]
pub struct SlurmSubmit {
    /// The sweep directory.
    pub dir: PathBuf,
    /// The `capsule` executable the tasks call.
    pub executable: PathBuf,
    pub options: SlurmOptions,
}

/// What [`submit`] did.
#[derive(Clone, Debug)]
pub struct SubmitReport {
    /// The array job id and its script, if anything was submitted.
    pub job: Option<(String, PathBuf)>,
    /// Every run with its state before the submission, and whether it was submitted now.
    pub runs: Vec<(String, RunState, bool)>,
    /// Why `sacct` could not be asked, if it was needed.
    pub note: Option<String>,
}

fn record_error(path: &Path, message: impl std::fmt::Display) -> SlurmError {
    SlurmError::Record {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// The submissions recorded under `dir` (none yet: empty).
pub fn read_submissions(dir: &Path) -> Result<Vec<Submission>, SlurmError> {
    let path = dir.join(RECORD);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| record_error(&path, e)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(record_error(&path, e)),
    }
}

fn write_submissions(dir: &Path, submissions: &[Submission]) -> Result<(), SlurmError> {
    let path = dir.join(RECORD);
    let text = serde_json::to_string_pretty(submissions).expect("plain data serialises");
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text + "\n")
        .and_then(|_| std::fs::rename(&tmp, &path))
        .map_err(|e| record_error(&path, e))
}

/// The latest task each run was submitted as.
fn latest_tasks(runs: &[Run], submissions: &[Submission]) -> Vec<Option<TaskId>> {
    runs.iter()
        .map(|run| {
            submissions.iter().rev().find_map(|s| {
                s.runs
                    .iter()
                    .position(|id| id == &run.id)
                    .map(|i| (s.job.clone(), i))
            })
        })
        .collect()
}

/// `slurm_task.log` as key/value pairs (the last value of a key wins).
fn task_log(run: &Run) -> Option<Vec<(String, String)>> {
    let text = std::fs::read_to_string(run.dir.join(TASK_LOG)).ok()?;
    Some(
        text.lines()
            .filter_map(|l| l.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    )
}

/// Why an ended task left no complete summary, and whether it was cancelled.
fn failure(
    run: &Run,
    task: &Option<TaskId>,
    slurm: Option<&TaskState>,
) -> (String, bool, Option<Summary>) {
    let summary = Summary::read(&run.dir.join("summary.json")).ok().flatten();
    let log = task_log(run);
    let log_value = |key: &str| {
        log.as_ref().and_then(|l| {
            l.iter()
                .rev()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.clone())
        })
    };
    let case_changed =
        std::fs::read_to_string(run.case_path()).is_ok_and(|written| written != run.case_text);
    let mut parts = Vec::new();
    if case_changed {
        parts
            .push("its case.toml is not the sweep's case any more (the sweep changed)".to_string());
    }
    match slurm {
        Some(s) => parts.push(format!("Slurm: {} ({})", s.state, s.source)),
        None => {
            if let Some(task) = task {
                parts.push(format!("Slurm no longer knows task {}", task_label(task)));
            }
        }
    }
    let signalled = log_value("signal").is_some();
    if signalled {
        parts.push("the task got SIGTERM (scancel or its time limit)".into());
    }
    match (log.is_some(), log_value("exit_code")) {
        (_, Some(code)) => parts.push(format!("capsule run exit code {code}")),
        (true, None) => parts.push("the task ended before capsule run did (killed)".into()),
        (false, None) if task.is_some() => {
            parts.push(format!("no {TASK_LOG}: the task did not start"))
        }
        _ => {}
    }
    match summary.as_ref() {
        Some(s) if s.complete => {}
        Some(s) => parts.push(match s.error() {
            Some(e) => format!("summary.json: {e}"),
            None => "summary.json says \"complete\": false".into(),
        }),
        None if task.is_some() => parts.push("no summary.json".into()),
        None => {}
    }
    let cancelled = match slurm {
        Some(s) => s.is_cancelled(),
        None => signalled,
    };
    (parts.join("; "), cancelled, summary)
}

/// The state of every run of `runs` (in `dir`), and why `sacct` could not help if it was
/// needed. Slurm is only asked when something was submitted.
pub fn states(runs: &[Run], dir: &Path) -> Result<(Vec<RunState>, Option<String>), SlurmError> {
    let submissions = read_submissions(dir)?;
    let tasks = latest_tasks(runs, &submissions);
    let pending: Vec<TaskId> = runs
        .iter()
        .zip(&tasks)
        .filter(|(run, _)| already_complete(run).is_none())
        .filter_map(|(_, t)| t.clone())
        .collect();
    let (known, note) = queue::task_states(&pending)?;
    let mut out = Vec::new();
    for (run, task) in runs.iter().zip(tasks) {
        if let Some(summary) = already_complete(run) {
            out.push(RunState::Done(summary));
            continue;
        }
        let Some(task) = task else {
            // Never submitted to Slurm; a run of the local engine that failed left its trace.
            let ran =
                run.dir.join("summary.json").is_file() || run.dir.join("stderr.log").is_file();
            out.push(if ran {
                let (reason, cancelled, summary) = failure(run, &None, None);
                RunState::Failed {
                    task: None,
                    reason: if reason.is_empty() {
                        "no complete summary.json".into()
                    } else {
                        reason
                    },
                    cancelled,
                    summary,
                }
            } else {
                RunState::NotSubmitted
            });
            continue;
        };
        let slurm = known.get(&task);
        if let Some(s) = slurm {
            if s.is_pending() {
                out.push(RunState::Pending(task));
                continue;
            }
            if s.is_running() {
                out.push(RunState::Running(task));
                continue;
            }
        }
        let (reason, cancelled, summary) = failure(run, &Some(task.clone()), slurm);
        out.push(RunState::Failed {
            task: Some(task),
            reason,
            cancelled,
            summary,
        });
    }
    Ok((out, note))
}

/// Submit every run of `sweep` that is neither done nor queued nor running, as one job array.
pub fn submit(sweep: &Sweep, settings: &SlurmSubmit) -> Result<SubmitReport, SlurmError> {
    let dir = std::path::absolute(&settings.dir).map_err(|cause| SweepError::Io {
        path: settings.dir.clone(),
        action: "resolve the sweep directory",
        cause,
    })?;
    // `#SBATCH --chdir=DIR` is one word: sbatch would cut a path at a blank.
    if dir.to_string_lossy().contains(char::is_whitespace) {
        return Err(record_error(
            &dir,
            "the sweep directory of the Slurm engine may not contain blanks \
             (its path is an #SBATCH --chdir line): choose another --out",
        ));
    }
    let runs = sweep.runs(&dir)?;
    let io = |path: &Path, action: &'static str| {
        let path = path.to_path_buf();
        move |cause| SweepError::Io {
            path,
            action,
            cause,
        }
    };
    std::fs::create_dir_all(dir.join("slurm")).map_err(io(&dir, "create the sweep directory"))?;
    let (states, note) = states(&runs, &dir)?;
    let chosen: Vec<&Run> = runs
        .iter()
        .zip(&states)
        .filter(|(_, s)| matches!(s, RunState::NotSubmitted | RunState::Failed { .. }))
        .map(|(r, _)| r)
        .collect();
    let mut report = SubmitReport {
        job: None,
        runs: runs
            .iter()
            .zip(&states)
            .map(|(r, s)| (r.id.clone(), s.clone(), chosen.iter().any(|c| c.id == r.id)))
            .collect(),
        note,
    };
    if chosen.is_empty() {
        return Ok(report);
    }
    let mut submissions = read_submissions(&dir)?;
    let n = submissions.len() + 1;
    let ids: Vec<String> = chosen.iter().map(|r| r.id.clone()).collect();
    let script_rel = format!("slurm/{}", script_name(n));
    let script = dir.join(&script_rel);
    let text = render(&ScriptSpec {
        name: &sweep.name,
        sweep_file: &sweep.path,
        sweep_dir: &dir,
        executable: &settings.executable,
        fluid: &sweep.fluid,
        submission: n,
        runs: &ids,
        options: &settings.options,
    });
    std::fs::write(&script, text).map_err(io(&script, "write the sbatch script"))?;
    let refused = |test_only: bool| {
        move |message: String| SlurmError::Refused {
            sweep: sweep.path.clone(),
            test_only,
            options: settings.options.describe(),
            message,
        }
    };
    if let Err(message) = queue::sbatch(&script, true)? {
        let _ = std::fs::remove_file(&script);
        return Err(refused(true)(message));
    }
    std::fs::create_dir_all(dir.join("runs")).map_err(io(&dir, "create the sweep directory"))?;
    let sweep_copy = dir.join("sweep.toml");
    std::fs::copy(&sweep.path, &sweep_copy).map_err(io(&sweep_copy, "copy the sweep file"))?;
    for run in &chosen {
        prepare(run)?;
        let log = run.dir.join(TASK_LOG);
        match std::fs::remove_file(&log) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(io(&log, "remove the previous task's log")(e).into())
            }
            _ => {}
        }
    }
    let job = queue::sbatch(&script, false)?.map_err(refused(false))?;
    submissions.push(Submission {
        job: job.clone(),
        script: script_rel,
        runs: ids,
    });
    write_submissions(&dir, &submissions)?;
    report.job = Some((job, script));
    Ok(report)
}

/// The outcome of each run for `sweep.csv`, once no task is queued or running.
fn results(runs: &[Run], states: &[RunState]) -> Vec<RunResult> {
    runs.iter()
        .zip(states)
        .map(|(run, state)| match state {
            RunState::Done(summary) => outcome(run, RunStatus::Completed, Some(summary.clone())),
            RunState::Failed {
                reason, summary, ..
            } => {
                let exit_code = task_log(run).and_then(|l| {
                    l.iter()
                        .rev()
                        .find(|(k, _)| k == "exit_code")
                        .and_then(|(_, v)| v.parse().ok())
                });
                let failure = RunFailure {
                    exit_code,
                    reason: reason.clone(),
                    stderr_tail: tail(&run.dir.join("stderr.log"), STDERR_TAIL_LINES),
                };
                outcome(run, RunStatus::Failed(failure), summary.clone())
            }
            other => {
                let failure = RunFailure {
                    exit_code: None,
                    reason: other.word().to_string(),
                    stderr_tail: Vec::new(),
                };
                outcome(run, RunStatus::Failed(failure), None)
            }
        })
        .collect()
}

/// What `--collect` found.
#[derive(Debug)]
pub enum Collected {
    /// Tasks still queued or running: `sweep.csv` not written. The runs and their states.
    NotDone(Vec<(String, RunState)>),
    /// `sweep.csv` written; the runs without a complete summary, and why.
    Written {
        table: PathBuf,
        missing: Vec<(String, RunState)>,
    },
}

/// Write `sweep.csv` from the run directories once no task of the sweep is queued or running.
pub fn collect(sweep: &Sweep, dir: &Path) -> Result<Collected, SlurmError> {
    let runs = sweep.runs(dir)?;
    let (states, _) = states(&runs, dir)?;
    let named = |keep: fn(&RunState) -> bool| -> Vec<(String, RunState)> {
        runs.iter()
            .zip(&states)
            .filter(|(_, s)| keep(s))
            .map(|(r, s)| (r.id.clone(), s.clone()))
            .collect()
    };
    let active = named(RunState::is_active);
    if !active.is_empty() {
        return Ok(Collected::NotDone(active));
    }
    let table = dir.join("sweep.csv");
    let keys: Vec<String> = sweep.axes.iter().map(|a| a.key.clone()).collect();
    write_csv(
        &table,
        &keys,
        &results(&runs, &states),
        sweep.uncertainty.as_ref(),
    )?;
    Ok(Collected::Written {
        table,
        missing: named(|s| !matches!(s, RunState::Done(_))),
    })
}
