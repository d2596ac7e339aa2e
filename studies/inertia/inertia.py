"""Model only what a scene needs (issue 6): the coarse Fig. 3 scene through the throat with
`fluid.inertia` none / unsteady / full / auto and `flow.initial` rest / steady; the peak ΔP, its
time, the area drift and the wall time of each, against the most complete model (full
Navier–Stokes from rest, the paper's model); plus the single-phase case (one steady solve).

    /usr/bin/python3 studies/inertia/inertia.py --capsule /tmp/capsule-study \\
        --base cases/studies/fig3_coarse_study.toml --out results/inertia \\
        [--table results/inertia/table.md] [--figure docs/figures/inertia_pressure.png]

Every run uses studies/stability/runner.py (same classification and timeout). `auto` is also
resolved by `capsule check --json` (derived.inertia and its reason), printed in the table.
"""

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "stability"))
import runner  # noqa: E402

INERTIAS = ["none", "unsteady", "full", "auto"]
INITIALS = ["rest", "steady"]
REFERENCE = ("full", "rest")


def resolved_inertia(binary, case_path):
    """(inertia, reason) that `capsule check --json` prints for a case."""
    out = subprocess.run([str(binary), "check", str(case_path), "--json"], capture_output=True,
                         text=True, timeout=60)
    if out.returncode != 0:
        return ("?", out.stderr.strip())
    d = json.loads(out.stdout).get("derived", {})
    inertia = d.get("inertia") or d.get("resolved_inertia")
    reason = d.get("inertia_reason") or d.get("resolved_inertia_reason") or ""
    if isinstance(inertia, dict):
        reason = inertia.get("reason", reason)
        inertia = inertia.get("choice") or inertia.get("inertia") or inertia.get("value")
    return (inertia, reason)


def read_pressure(run_dir):
    t, p = [], []
    path = Path(run_dir) / "timeseries.csv"
    if not path.is_file():
        return t, p
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t.append(float(row["t_s"]))
            p.append(float(row["inlet_pressure_pa"]))
    return t, p


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--capsule", default="target/release/capsule")
    ap.add_argument("--base", default="cases/studies/fig3_coarse_study.toml")
    ap.add_argument("--single", default="cases/studies/single_phase_coarse_steady.toml")
    ap.add_argument("--out", default="results/inertia")
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--table", default="")
    ap.add_argument("--figure", default="")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run each case N times and keep the smallest wall time (the machine "
                         "is shared: single timings vary by ~30 %%)")
    args = ap.parse_args(argv)
    base = runner.load_case(args.base)
    out = Path(args.out)
    records = []
    for inertia in INERTIAS:
        for initial in INITIALS:
            rid = f"inertia={inertia}__initial={initial}"
            ov = {"fluid.inertia": inertia, "flow.initial": initial}
            rec = runner.run_case(args.capsule, base, ov, out / rid, args.timeout)
            walls = [rec["wall_time_s"]]
            for _ in range(args.repeat - 1):
                again = runner.run_case(args.capsule, base, ov, out / rid, args.timeout)
                if again["peak_pressure_pa"] != rec["peak_pressure_pa"]:
                    raise SystemExit(f"{rid}: a repeated run gave another peak "
                                     f"({again['peak_pressure_pa']} vs {rec['peak_pressure_pa']})")
                walls.append(again["wall_time_s"])
            if all(w is not None for w in walls):
                rec["wall_time_s"], rec["wall_times_s"] = min(walls), walls
            rec["inertia"], rec["initial"] = inertia, initial
            rec["resolved"] = resolved_inertia(args.capsule, out / rid / "case.toml")
            print(f"{rid:36s} {rec['class']:10s} peak {rec['peak_pressure_pa']} at "
                  f"{rec['peak_time_s']} s, wall {rec['wall_time_s']} s", flush=True)
            records.append(rec)
    single = runner.run_case(args.capsule, runner.load_case(args.single), {},
                             out / "single_phase", args.timeout)
    print(f"single phase: {single['class']} ΔP {single['single_phase_pressure_pa']} Pa, "
          f"wall {single['wall_time_s']} s", flush=True)
    (out / "results.json").write_text(json.dumps({"runs": records, "single": single}, indent=1))
    ref = next(r for r in records if (r["inertia"], r["initial"]) == REFERENCE)
    lines = ["| inertia (resolved) | initial | class | peak ΔP (Pa) | peak vs full/rest | "
             "peak time (s) | Δt_peak (ms) | area drift final | mean iter. | wall (s) | "
             "wall vs full/rest |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        if r["peak_pressure_pa"] is None:
            lines.append(f"| {r['inertia']} | {r['initial']} | {r['class']} {r['failure']} |"
                         " | | | | | | | |")
            continue
        rel = r["peak_pressure_pa"] / ref["peak_pressure_pa"] - 1
        dtp = (r["peak_time_s"] - ref["peak_time_s"]) * 1e3
        res = r["resolved"][0] if r["inertia"] == "auto" else r["inertia"]
        lines.append(
            f"| {r['inertia']} ({res}) | {r['initial']} | {r['class']} | "
            f"{r['peak_pressure_pa']:.6f} | {rel:+.2e} | {r['peak_time_s']:.3f} | {dtp:+.0f} | "
            f"{r['area_drift_final']:+.4f} | {r['mean_coupling_iterations']:.2f} | "
            f"{r['wall_time_s']:.2f} | {r['wall_time_s'] / ref['wall_time_s']:.2f} |")
    auto = next(r for r in records if r["inertia"] == "auto")
    lines.append("")
    lines.append(f"`auto` resolved to `{auto['resolved'][0]}`: {auto['resolved'][1]}")
    lines.append("")
    lines.append(f"Single phase (`{args.single}`): {single['class']}, ΔP = "
                 f"{single['single_phase_pressure_pa']:.6f} Pa, wall time "
                 f"{single['wall_time_s']:.3f} s (process {single['process_s']:.3f} s).")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.table:
        Path(args.table).write_text(text)
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
        fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4))
        t_ref, p_ref = read_pressure(out / ref["run"])
        for r in records:
            t, p = read_pressure(out / r["run"])
            ls = "-" if r["initial"] == "rest" else "--"
            for ax in (a1, a2):
                ax.plot(t, p, ls, lw=1, label=f"{r['inertia']}, {r['initial']}")
            if len(t) == len(t_ref) and r is not ref:
                a3.plot(t, (np.array(p) - np.array(p_ref)) * 1e3, ls, lw=1,
                        label=f"{r['inertia']}, {r['initial']}")
        a3.set_ylim(-1, 1)
        a3.set_xlabel("t (s)")
        a3.set_ylabel("ΔP − ΔP(full, rest)  (mPa)")
        a3.set_title("difference to full Navier–Stokes from rest")
        a3.legend(fontsize=6)
        a1.set_ylim(0.24, 0.37)
        a2.set_xlim(0, 0.08)
        a2.set_yscale("log")
        for ax in (a1, a2):
            ax.set_xlabel("t (s)")
            ax.set_ylabel("inlet ΔP (Pa)")
        a1.legend(fontsize=7)
        a1.set_title("coarse Fig. 3 (81×9, 80 pts), dt = 1 ms")
        a2.set_title("start-up (log scale)")
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
