//! Running the runs of a sweep as independent processes, `jobs` at a time.
//!
//! Each run is `EXE run SWEEP_DIR/runs/<id>/case.toml --fluid F --out SWEEP_DIR/runs/<id>
//! --quiet`, its standard output and error saved as `stdout.log` and `stderr.log` in the run
//! directory. A run succeeded when the process exits with 0 and its `summary.json` says
//! `"complete": true`. A run that fails (non-zero exit, killed, no summary, or
//! `"complete": false`) is reported with its exit code and the last lines of its stderr log,
//! and the other runs go on. A run is skipped when its directory already holds the same
//! `case.toml` and a complete `summary.json` (resuming an interrupted sweep; changing the
//! sweep's `[set]` or the base case reruns the runs it changes).

use super::table::{write_csv, Summary};
use super::{Run, Sweep, SweepError};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// How many lines of a failed run's stderr log are reported.
pub const STDERR_TAIL_LINES: usize = 20;

/// Settings of [`run_sweep`].
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The sweep directory (`runs/`, `sweep.csv`).
    pub dir: PathBuf,
    /// Runs at a time (≥ 1).
    pub jobs: usize,
    /// The `capsule` executable each run calls (the CLI passes `current_exe()`; tests pass
    /// a stand-in).
    pub executable: PathBuf,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunStatus {
    /// Already complete in its directory; not run again.
    Skipped,
    /// Ran and completed.
    Completed,
    /// Ran and failed; the other runs went on.
    Failed(RunFailure),
}

/// Why a run failed.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFailure {
    /// The exit code, `None` if the process was killed by a signal or did not start.
    pub exit_code: Option<i32>,
    /// One line: what went wrong (with the summary's `error` when it has one).
    pub reason: String,
    /// The last lines of `stderr.log`.
    pub stderr_tail: Vec<String>,
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    pub index: usize,
    /// For a coarse companion (`[uncertainty]`): the index of the run it is the companion of.
    pub companion_of: Option<usize>,
    pub id: String,
    pub dir: PathBuf,
    pub values: Vec<(String, toml::Value)>,
    pub status: RunStatus,
    /// Its `summary.json`, when there is one.
    pub summary: Option<Summary>,
}

/// Progress reported to the caller while the sweep runs.
#[derive(Debug)]
pub enum SweepEvent<'a> {
    /// A run's process starts.
    Started { run: &'a Run, total: usize },
    /// A run ended or was skipped.
    Finished { result: &'a RunResult, total: usize },
}

/// Run every run of `sweep` not yet complete in `options.dir`, then write
/// `options.dir/sweep.csv`. Returns the outcome of each run in grid order; a failed run is
/// an outcome, not an error. Errors are a sweep that does not expand, or files that cannot
/// be written.
pub fn run_sweep(
    sweep: &Sweep,
    options: &SweepOptions,
    on_event: &(dyn Fn(&SweepEvent) + Sync),
) -> Result<Vec<RunResult>, SweepError> {
    let runs = sweep.runs(&options.dir)?;
    let io = |path: &Path, action: &'static str| {
        let path = path.to_path_buf();
        move |cause| SweepError::Io {
            path,
            action,
            cause,
        }
    };
    std::fs::create_dir_all(options.dir.join("runs"))
        .map_err(io(&options.dir, "create the sweep directory"))?;
    let sweep_copy = options.dir.join("sweep.toml");
    std::fs::copy(&sweep.path, &sweep_copy).map_err(io(&sweep_copy, "copy the sweep file"))?;

    let total = runs.len();
    let mut results: Vec<Option<RunResult>> = vec![None; total];
    let mut pending = Vec::new();
    for run in &runs {
        if let Some(summary) = already_complete(run) {
            let result = outcome(run, RunStatus::Skipped, Some(summary));
            on_event(&SweepEvent::Finished {
                result: &result,
                total,
            });
            results[run.index] = Some(result);
        } else {
            prepare(run)?;
            pending.push(run);
        }
    }

    let next = AtomicUsize::new(0);
    let finished = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.max(1).min(pending.len()) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(run) = pending.get(i) else { break };
                on_event(&SweepEvent::Started { run, total });
                let result = execute(run, &sweep.fluid, &options.executable);
                on_event(&SweepEvent::Finished {
                    result: &result,
                    total,
                });
                finished.lock().expect("no worker panics").push(result);
            });
        }
    });
    for result in finished.into_inner().expect("no worker panics") {
        let index = result.index;
        results[index] = Some(result);
    }
    let results: Vec<RunResult> = results
        .into_iter()
        .map(|r| r.expect("every run has an outcome"))
        .collect();
    let keys: Vec<String> = sweep.axes.iter().map(|a| a.key.clone()).collect();
    write_csv(
        &options.dir.join("sweep.csv"),
        &keys,
        &results,
        sweep.uncertainty.as_ref(),
    )?;
    Ok(results)
}

/// The run's summary if its directory holds this very case and a complete summary.
pub(crate) fn already_complete(run: &Run) -> Option<Summary> {
    let written = std::fs::read_to_string(run.case_path()).ok()?;
    if written != run.case_text {
        return None;
    }
    Summary::read(&run.dir.join("summary.json"))
        .ok()
        .flatten()
        .filter(|s| s.complete)
}

/// Create the run directory, write its case and drop a summary left by an earlier attempt
/// (so that a run that dies early is not read as the earlier one).
pub(crate) fn prepare(run: &Run) -> Result<(), SweepError> {
    let io = |path: PathBuf, action| {
        move |cause| SweepError::Io {
            path,
            action,
            cause,
        }
    };
    std::fs::create_dir_all(&run.dir).map_err(io(run.dir.clone(), "create the run directory"))?;
    let summary = run.dir.join("summary.json");
    match std::fs::remove_file(&summary) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(io(summary, "remove the stale summary")(e))
        }
        _ => {}
    }
    std::fs::write(run.case_path(), &run.case_text)
        .map_err(io(run.case_path(), "write the run's case"))
}

pub(crate) fn outcome(run: &Run, status: RunStatus, summary: Option<Summary>) -> RunResult {
    RunResult {
        index: run.index,
        companion_of: run.companion_of,
        id: run.id.clone(),
        dir: run.dir.clone(),
        values: run.values.clone(),
        status,
        summary,
    }
}

/// Run one case as its own process and judge the outcome.
fn execute(run: &Run, fluid: &str, executable: &Path) -> RunResult {
    let stderr_path = run.dir.join("stderr.log");
    let failed = |exit_code, reason: String, summary: Option<Summary>| {
        // The run's own account of what stopped it, when its summary has one.
        let reason = match summary.as_ref().and_then(Summary::error) {
            Some(message) => format!("{reason}: {message}"),
            None => reason,
        };
        let failure = RunFailure {
            exit_code,
            reason,
            stderr_tail: tail(&stderr_path, STDERR_TAIL_LINES),
        };
        outcome(run, RunStatus::Failed(failure), summary)
    };
    let logs = File::create(run.dir.join("stdout.log"))
        .and_then(|out| Ok((out, File::create(&stderr_path)?)));
    let (stdout, stderr) = match logs {
        Ok(files) => files,
        Err(e) => return failed(None, format!("cannot create the log files: {e}"), None),
    };
    let status = Command::new(executable)
        .arg("run")
        .arg(run.case_path())
        .args(["--fluid", fluid, "--out"])
        .arg(&run.dir)
        .arg("--quiet")
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .status();
    let status = match status {
        Ok(status) => status,
        Err(e) => {
            return failed(
                None,
                format!("cannot start {}: {e}", executable.display()),
                None,
            )
        }
    };
    let summary = Summary::read(&run.dir.join("summary.json"));
    match (status.code(), summary) {
        (Some(0), Ok(Some(summary))) if summary.complete => {
            outcome(run, RunStatus::Completed, Some(summary))
        }
        (Some(0), Ok(Some(summary))) => failed(
            Some(0),
            "exit code 0 but summary.json says \"complete\": false".into(),
            Some(summary),
        ),
        (Some(0), Ok(None)) => failed(Some(0), "exit code 0 but no summary.json".into(), None),
        (Some(0), Err(e)) => failed(Some(0), format!("exit code 0 but {e}"), None),
        (Some(code), summary) => failed(
            Some(code),
            format!("exit code {code}"),
            summary.ok().flatten(),
        ),
        (None, summary) => failed(None, format!("killed ({status})"), summary.ok().flatten()),
    }
}

/// The last `n` lines of a text file (empty if it cannot be read).
pub(crate) fn tail(path: &Path, n: usize) -> Vec<String> {
    let text = std::fs::read(path)
        .map(|bytes| String::from_utf8_lossy(&bytes).into_owned())
        .unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..]
        .iter()
        .map(|l| l.to_string())
        .collect()
}
