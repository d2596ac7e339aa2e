"""Stability at the extremes (issue 6): one-at-a-time lines through the coarse Fig. 3 base and a
Ca_s × dt × coupling-scheme plane; every run short and classified (studies/stability/runner.py).

    /usr/bin/python3 studies/stability/stability.py --capsule /tmp/capsule-study \\
        --base cases/studies/fig3_coarse_study.toml --out results/stability --jobs 1
    /usr/bin/python3 studies/stability/plot_stability.py results/stability -o docs/figures

Run length: :func:`run_end` — 100 steps, at most 0.5 s of simulated time and at most a quarter
of the transit time L/V̄ (so that at Re = 50 the capsule does not simply leave through the
outlet). Output: ``OUT/results.json`` (one record per run, see runner.run_case) and
``OUT/results.csv``.
"""

import argparse
import csv
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import runner  # noqa: E402

STEPS = 100
MAX_END_S = 0.5

# One-at-a-time lines through the base (Ca_s = 0.06, dt = 1e-3 s, α = 0.1, ā = 1.63, Re = 1,
# the base's coupling: iqn-imvj with stream-function sampling). The Re line lets `inertia = "auto"` choose (full convection above Re = 1).
LINES = {
    "capillary_number": ("capsule.capillary_number",
                         [1e-3, 3e-3, 1e-2, 3e-2, 0.06, 0.1, 0.3, 1.0, 3.0, 10.0], {}),
    "dt": ("time.dt", [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2], {}),
    "pre_inflation": ("capsule.pre_inflation", [0.0, 0.02, 0.05, 0.1, 0.15, 0.2], {}),
    "radius_ratio": ("capsule.radius_ratio",
                     [0.5, 0.8, 1.0, 1.2, 1.4, 1.63, 1.8, 2.0, 2.2], {}),
    "reynolds": ("flow.reynolds", [1e-3, 1e-2, 0.1, 1.0, 5.0, 10.0, 20.0, 50.0],
                 {"fluid.inertia": "auto"}),
    "scheme": ("coupling.scheme", ["explicit", "constant", "aitken", "iqn-ils", "iqn-imvj"], {}),
}
PLANE_CA = [1e-3, 1e-2, 0.06, 0.3, 1.0, 10.0]
PLANE_DT = [1e-5, 1e-4, 1e-3, 3e-3, 1e-2]
PLANE_SCHEMES = ["explicit", "aitken", "iqn-ils", "iqn-imvj"]


def run_end(base, overrides):
    """Simulated time of a run: STEPS steps of its dt, at most MAX_END_S and L/(4V̄)."""
    case = runner.make_case(base, overrides, "probe")
    dt = case["time"]["dt"]
    length = case.get("channel", {}).get("length", 4.5e-3)
    hs = case.get("channel", {}).get("hs", 0.5e-3)
    flow, fluid = case["flow"], case["fluid"]
    v = flow.get("mean_velocity") or flow["reynolds"] * fluid["viscosity"] / (
        fluid["density"] * 2 * hs)
    return min(STEPS * dt, MAX_END_S, 0.25 * length / v)


def tag(value):
    return f"{value:g}" if isinstance(value, float) else str(value)


def plan(base):
    """(group, run id, overrides) of every run."""
    runs = []
    for line, (key, values, extra) in LINES.items():
        for v in values:
            ov = dict(extra)
            ov[key] = v
            runs.append((f"line_{line}", f"{line}={tag(v)}", ov))
    for scheme in PLANE_SCHEMES:
        for ca in PLANE_CA:
            for dt in PLANE_DT:
                ov = {"capsule.capillary_number": ca, "time.dt": dt, "coupling.scheme": scheme}
                runs.append(("plane", f"scheme={scheme}__ca={tag(ca)}__dt={tag(dt)}", ov))
    for _, _, ov in runs:
        ov["time.end"] = run_end(base, ov)
        ov["output.fields_every"] = 0
        ov["output.snapshots_every"] = 0
    return runs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--capsule", default="target/release/capsule")
    ap.add_argument("--base", default="cases/studies/fig3_coarse_study.toml")
    ap.add_argument("--out", default="results/stability")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=180.0, help="per run, seconds")
    ap.add_argument("--only", default="", help="run only groups containing this text")
    args = ap.parse_args(argv)
    base = runner.load_case(args.base)
    out = Path(args.out)
    runs = [r for r in plan(base) if args.only in r[0]]

    def one(item):
        group, rid, ov = item
        rec = runner.run_case(args.capsule, base, ov, out / group / rid, args.timeout)
        rec["group"] = group
        print(f"{group:24s} {rid:40s} {rec['class']:10s} {rec['failure']}", flush=True)
        return rec

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        records = list(pool.map(one, runs))
    old = []
    if (out / "results.json").is_file() and args.only:
        keep = {(r["group"], r["run"]) for r in records}
        old = [r for r in json.loads((out / "results.json").read_text())
               if (r["group"], r["run"]) not in keep]
    records = old + records
    (out / "results.json").write_text(json.dumps(records, indent=1))
    cols = ["group", "run", "class", "failure", "steps", "rejected_steps", "t_s", "end_s",
            "peak_pressure_pa", "area_drift_max_abs", "mean_coupling_iterations",
            "max_coupling_iterations", "wall_time_s", "process_s", "error"]
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(records)
    bugs = [r for r in records if r["class"] in ("silent-nan", "timeout")]
    print(f"{len(records)} runs; " + ", ".join(
        f"{c}: {sum(r['class'] == c for r in records)}" for c in runner.CLASSES))
    return 1 if bugs else 0


if __name__ == "__main__":
    sys.exit(main())
