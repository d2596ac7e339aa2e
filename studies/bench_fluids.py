#!/usr/bin/python3
"""Side-by-side wall time of one case with the Rust and the FEniCSx fluid (docs/BENCHMARKS.md).

The runs alternate, Rust then FEniCSx, ``--repeat`` times, so that both share the machine's
load; each run's ``wall_time_s`` (the single-phase solve, the start-up probe and the steps)
comes from its ``summary.json``, its CPU time (the run and the processes it waited for: the
FEniCSx server and its ranks) from ``getrusage``. Prints one row per run, the medians, their ratio, the
per-step medians of ``step_wall_s`` (the steady cost of a step) and the load average, and
writes the same as JSON. Runs that fail or that disagree on the peak by more than the
coupling tolerance allows are reported, not hidden.

    /usr/bin/python3 studies/bench_fluids.py CASE --capsule target/release/capsule \
        --repeat 3 --out /tmp/bench
"""

import argparse
import csv
import json
import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path


def one_run(capsule, case, fluid, out):
    cmd = [capsule, "run", str(case), "--fluid", fluid, "--out", str(out), "--force",
           "--quiet"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the run and the processes it waited for (the FEniCSx server and its
    # ranks): on a loaded machine, closer to what the run costs than its wall time.
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    summary_path = out / "summary.json"
    if proc.returncode != 0 or not summary_path.is_file():
        sys.exit(f"bench_fluids: {' '.join(cmd)} failed (exit {proc.returncode}):\n"
                 f"{proc.stderr.strip()[-2000:]}")
    summary = json.loads(summary_path.read_text())
    with open(out / "timeseries.csv") as f:
        steps = [float(r["step_wall_s"]) for r in csv.DictReader(f)]
    return {
        "fluid": fluid,
        "wall_time_s": summary["wall_time_s"],
        "median_step_s": statistics.median(steps),
        "steps": summary["steps"],
        "mean_coupling_iterations": summary["mean_coupling_iterations"],
        "peak_pressure_pa": summary["peak_pressure_pa"],
        "cpu_s": cpu,
        "load": os.getloadavg()[0],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("case", type=Path)
    ap.add_argument("--capsule", default="target/release/capsule")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    if not args.case.is_file():
        print(f"bench_fluids: no case file {args.case}", file=sys.stderr)
        return 2
    if args.repeat < 1:
        print(f"bench_fluids: --repeat {args.repeat}: expected at least 1", file=sys.stderr)
        return 2
    rows = []
    for i in range(args.repeat):
        for fluid in ("rust", "fenicsx"):
            row = one_run(args.capsule, args.case, fluid, args.out / f"{fluid}{i + 1}")
            row["run"] = i + 1
            rows.append(row)
            print(f"{fluid:8s} run {i + 1}: wall {row['wall_time_s']:8.1f} s, CPU "
                  f"{row['cpu_s']:8.1f} s, median step "
                  f"{1e3 * row['median_step_s']:7.1f} ms, {row['mean_coupling_iterations']:.2f} "
                  f"it/step, peak {row['peak_pressure_pa']:.10f} Pa, load {row['load']:.1f}",
                  flush=True)
    med = {f: statistics.median(r["wall_time_s"] for r in rows if r["fluid"] == f)
           for f in ("rust", "fenicsx")}
    step = {f: statistics.median(r["median_step_s"] for r in rows if r["fluid"] == f)
            for f in ("rust", "fenicsx")}
    cpu = {f: statistics.median(r["cpu_s"] for r in rows if r["fluid"] == f)
           for f in ("rust", "fenicsx")}
    peaks = [r["peak_pressure_pa"] for r in rows]
    result = {
        "case": str(args.case),
        "runs": rows,
        "median_wall_s": med,
        "median_step_s": step,
        "median_cpu_s": cpu,
        "ratio_wall": med["fenicsx"] / med["rust"],
        "ratio_step": step["fenicsx"] / step["rust"],
        "peak_spread_rel": (max(peaks) - min(peaks)) / max(peaks),
    }
    (args.out / "bench.json").write_text(json.dumps(result, indent=1))
    print(f"median wall: Rust {med['rust']:.1f} s, FEniCSx {med['fenicsx']:.1f} s, "
          f"FEniCSx/Rust {result['ratio_wall']:.2f}x; median step: "
          f"{1e3 * step['rust']:.1f} vs {1e3 * step['fenicsx']:.1f} ms "
          f"({result['ratio_step']:.2f}x); median CPU: {cpu['rust']:.1f} vs "
          f"{cpu['fenicsx']:.1f} s; peaks agree to {result['peak_spread_rel']:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
