"""Run single `capsule run` cases for the studies of docs/STUDIES.md and classify their end.

Shared by studies/stability, studies/inertia and studies/accuracy (they import it from here).

A study run is the base case (a TOML file, e.g. cases/studies/fig3_coarse_study.toml) with a few
dotted keys changed (``{"time.dt": 1e-4, "coupling.scheme": "explicit"}``), written to
``RUN_DIR/case.toml`` and run as its own process,
``capsule run RUN_DIR/case.toml --fluid rust|fenicsx --out RUN_DIR --quiet --force``, with a wall-clock
timeout (a hang is a result, not a stuck study). Its end is classified by :func:`classify`
from the exit code, ``summary.json`` and ``timeseries.csv``:

- ``converged``: complete, no rejected step;
- ``recovered``: complete, some steps rejected and retried with a smaller dt;
- ``failed``: the run stopped with an error; ``failure`` names it from the summary's
  machine-readable ``error_kind`` (protocol/README.md "Error kinds"; :data:`FAILURE_NAMES`),
  never from the English text of ``error``;
- ``rejected``: the case did not validate (exit 2, no summary), e.g. a capsule touching the wall;
- ``timeout``: killed after the timeout (a hang, or just too slow: the report says which);
- ``silent-nan``: a bug: complete (or failed) but a non-finite number in ``timeseries.csv`` or in
  the summary's figures without an error that says so.
"""

import csv
import json
import math
import re
import subprocess
import time
import tomllib
from pathlib import Path

CLASSES = ["converged", "recovered", "failed", "rejected", "timeout", "silent-nan"]

# The study's name of each error kind of summary.json (`error_kind`); a point outside is
# split by where it was (the outlet x = L, or the wall/axis).
FAILURE_NAMES = {
    "non_finite": "non-finite",
    "diverged": "coupling diverged",
    "not_converged": "not converged",
    "solve_failed": "linear solve failed",
    "peer_gone": "fluid gone",
}

VALIDATION = re.compile(r"`([a-z_]+\.[a-z_]+)` = ([^:]+): expected")


def set_dotted(table, key, value):
    """``set_dotted(t, "time.dt", 1e-4)`` sets ``t["time"]["dt"]`` (tables created as needed)."""
    parts = key.split(".")
    for p in parts[:-1]:
        table = table.setdefault(p, {})
        if not isinstance(table, dict):
            raise ValueError(f"`{key}`: `{p}` is not a table")
    table[parts[-1]] = value


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite value {v} has no TOML form here")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    raise ValueError(f"value {v!r} of type {type(v).__name__}: expected bool, int, float or str")


def dump_toml(table):
    """TOML text of a case table: top-level scalars, then one ``[section]`` per sub-table
    (cases are two levels deep). Round-trips through tomllib (tested)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for k, v in table.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            for kk, vv in v.items():
                if isinstance(vv, dict):
                    raise ValueError(f"`{k}.{kk}`: nested tables deeper than two levels")
                lines.append(f"{kk} = {_toml_value(vv)}")
    return "\n".join(lines) + "\n"


def load_case(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def make_case(base, overrides, name):
    case = json.loads(json.dumps(base))  # deep copy
    case["name"] = name
    for k, v in overrides.items():
        set_dotted(case, k, v)
    return case


def nonfinite_in_timeseries(path):
    """(step, column) of the first non-finite number in a timeseries.csv, or None."""
    if not Path(path).is_file():
        return None
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            for col, text in row.items():
                try:
                    x = float(text)
                except (TypeError, ValueError):
                    return (row.get("step"), col)
                if not math.isfinite(x):
                    return (row.get("step"), col)
    return None


def failure_kind(summary):
    """The failure named by a summary's ``error_kind`` (with ``error_attempts`` and
    ``error_point_m``): ``"not converged (after 5 attempts)"`` for a step that failed after its
    retries (its kind is the last, smallest-dt attempt's), ``"point outside (outlet)"`` for a
    point at or past x = L (``settings.channel.length``). A summary without a kind (written
    before summaries had one) is ``"unknown (no error_kind)"``."""
    kind = (summary or {}).get("error_kind")
    if not kind:
        return "unknown (no error_kind)"
    if kind == "point_outside":
        point = summary.get("error_point_m")
        length = ((summary.get("settings") or {}).get("channel") or {}).get("length")
        at_outlet = point is not None and length is not None and point[0] >= length * (1 - 1e-9)
        name = "point outside (outlet)" if at_outlet else "point outside (wall/axis)"
    else:
        name = FAILURE_NAMES.get(kind, kind.replace("_", " "))
    attempts = summary.get("error_attempts")
    return f"{name} (after {attempts} attempts)" if attempts else name


def classify(returncode, summary, stderr, timed_out, nonfinite):
    """(class, failure) of a run; ``failure`` is "" unless the class is failed/rejected/
    silent-nan/timeout. ``summary`` is the parsed summary.json or None, ``nonfinite`` the
    result of :func:`nonfinite_in_timeseries`."""
    if timed_out:
        return "timeout", "killed after the timeout"
    if summary is None:
        m = VALIDATION.search(stderr or "")
        if returncode == 2 and m:
            return "rejected", f"case rejected: {m.group(1)}"
        return "failed", f"no summary.json (exit {returncode}): {(stderr or '').strip()[:200]}"
    error = summary.get("error")
    figures = [summary.get("peak_pressure_pa"), summary.get("single_phase_pressure_pa")]
    bad_figure = any(isinstance(x, float) and not math.isfinite(x) for x in figures)
    if summary.get("complete"):
        if nonfinite is not None or bad_figure:
            where = f"step {nonfinite[0]}, column {nonfinite[1]}" if nonfinite else "summary"
            return "silent-nan", f"complete but non-finite value ({where})"
        if returncode != 0:
            return "failed", f"complete: true but exit {returncode}"
        return ("recovered" if summary.get("rejected_steps", 0) > 0 else "converged"), ""
    if not error:
        return "silent-nan", f"complete: false without an error (exit {returncode})"
    failure = failure_kind(summary)
    if nonfinite is not None and not failure.startswith("non-finite"):
        return "silent-nan", (f"non-finite value at step {nonfinite[0]}, column {nonfinite[1]} "
                              f"written before the error: {failure}")
    return "failed", failure


def run_case(binary, base, overrides, run_dir, timeout_s=120.0, fluid="rust"):
    """Write and run one case with the given fluid (``rust`` or ``fenicsx``: the latter makes
    `capsule run` start and own a FEniCSx server); returns :func:`record` of the run."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    case = make_case(base, overrides, run_dir.name.replace("/", "_") or "run")
    case.setdefault("output", {})["dir"] = str(run_dir)
    case_path = run_dir / "case.toml"
    case_path.write_text(dump_toml(case))
    for stale in ("summary.json", "timeseries.csv"):
        (run_dir / stale).unlink(missing_ok=True)
    cmd = [str(binary), "run", str(case_path), "--fluid", fluid, "--out", str(run_dir),
           "--quiet", "--force"]
    start = time.monotonic()
    timed_out = False
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
        rc, stderr = proc.returncode, proc.stderr
    except subprocess.TimeoutExpired as e:
        timed_out, rc = True, None
        stderr = e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or "")
    rec = record(run_dir, overrides, rc, stderr, timed_out, case["time"]["end"])
    rec["process_s"] = time.monotonic() - start
    rec["fluid"] = fluid
    return rec


def record(run_dir, overrides, returncode, stderr, timed_out, end_s):
    """The study record of a run directory: the overrides, the class, the failure and the
    summary's figures. Also reads runs made elsewhere (e.g. by `capsule sweep`) with
    ``returncode = 0``."""
    run_dir = Path(run_dir)
    summary = None
    if (run_dir / "summary.json").is_file():
        try:
            summary = json.loads((run_dir / "summary.json").read_text())
        except json.JSONDecodeError:
            summary = None
    nonfinite = nonfinite_in_timeseries(run_dir / "timeseries.csv")
    cls, failure = classify(returncode, summary, stderr, timed_out, nonfinite)
    s = summary or {}
    drift = s.get("area_drift") or {}
    return {
        "run": run_dir.name, "overrides": overrides, "class": cls, "failure": failure,
        "error": s.get("error") or (stderr.strip() if cls in ("rejected", "failed") else ""),
        "error_kind": s.get("error_kind"), "error_attempts": s.get("error_attempts"),
        "error_point_m": s.get("error_point_m"),
        "length_m": ((s.get("settings") or {}).get("channel") or {}).get("length"),
        "returncode": returncode, "process_s": None, "steps": s.get("steps"),
        "rejected_steps": s.get("rejected_steps"), "t_s": s.get("t_s"),
        "end_s": end_s,
        "peak_pressure_pa": s.get("peak_pressure_pa"), "peak_time_s": s.get("peak_time_s"),
        "peak_after_retry": s.get("peak_after_retry"),
        "single_phase_pressure_pa": s.get("single_phase_pressure_pa"),
        "area_drift_final": drift.get("final"), "area_drift_max_abs": drift.get("max_abs"),
        "mean_coupling_iterations": s.get("mean_coupling_iterations"),
        "fluid_solves": s.get("fluid_solves"),
        "max_coupling_iterations": s.get("max_coupling_iterations"),
        "wall_time_s": s.get("wall_time_s"),
    }
