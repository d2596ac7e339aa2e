#!/usr/bin/python3
"""A train of capsules through pore throats in series against the same capsules alone
(docs/SCENES.md "A train through two throats"):

    /usr/bin/python3 studies/train_throats.py [--case cases/scenes/train_two_throats.toml] \\
        [--out /tmp/train_throats] [--binary target/release/capsule] [-o FIGURE.png]

Writes, beside the train, one case per capsule with that capsule alone (the case's first
``[[capsule]]`` table at each train position, as studies/train_spacing.py does), runs them all
with the Rust fluid, and compares the train's ΔP(t) with the sum of the singles,
``ΔP_single-phase + Σ_k (ΔP_k(t) − ΔP_single-phase)``: the superposition a train of
non-interacting capsules would give. Printed: the largest and mean relative difference of the
two over the run (after the start-up transient), and for each capsule and throat the passage
peaks of the train (``summary.json`` ``capsules[k].passages``) against the capsule alone.
"""

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "studies"))
from train_spacing import case_text, run, split_base  # noqa: E402


def centres(text):
    """The ``centre_x`` of each ``[[capsule]]`` table, in order."""
    out = []
    for table in text.split("[[capsule]]")[1:]:
        for line in table.splitlines():
            if line.strip().startswith("centre_x"):
                out.append(float(line.split("=")[1].split("#")[0]))
    return out


def pressure(rows):
    return (np.array([float(r["t_s"]) for r in rows]),
            np.array([float(r["inlet_pressure_pa"]) for r in rows]))


def compare(train_rows, train_summary, singles):
    """The train's ΔP(t) against the superposition of the singles, over the steps all runs
    have (a run ends early when its foremost front reaches the outlet)."""
    t, p = pressure(train_rows)
    runs = [pressure(rows) for rows, _ in singles]
    n = min([len(t)] + [len(ts) for ts, _ in runs])
    t, p = t[:n], p[:n]
    p0 = train_summary["single_phase_pressure_pa"]
    superposed = np.full_like(p, p0)
    for (ts, ps), (_, summary) in zip(runs, singles):
        if np.max(np.abs(ts[:n] - t)) > 1e-12:
            raise ValueError("a single run does not have the train's steps (a halved step?)")
        superposed += ps[:n] - summary["single_phase_pressure_pa"]
    start = train_summary.get("startup_excluded_until_s") or 0.0
    keep = t >= start
    rel = np.abs(p[keep] - superposed[keep]) / np.abs(superposed[keep])
    return t, p, superposed, float(rel.max()), float(rel.mean())


def figure(t, p, superposed, single, start, n, path):
    """ΔP(t) of the train and the superposition, after the start-up transient."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keep = t >= start
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t[keep], p[keep], label=f"train of {n}")
    ax.plot(t[keep], superposed[keep], "--", label="sum of the capsules alone")
    ax.axhline(single, color="k", lw=0.8, ls=":", label="single phase")
    ax.set(xlabel="t (s)", ylabel="ΔP (Pa)", title=f"{n} capsules through two throats")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"written {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default=str(REPO / "cases/scenes/train_two_throats.toml"))
    ap.add_argument("--out", default="/tmp/train_throats")
    ap.add_argument("--binary", default=str(REPO / "target/release/capsule"))
    ap.add_argument("-o", "--output", help="figure (PNG)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = Path(args.case).read_text()
    head, capsule_lines, tail = split_base(text)
    xs = centres(text)
    train_rows, train_summary = run(args.binary, Path(args.case), out / "train")
    if train_rows is None:
        print(f"the train failed: {train_summary.get('error')}", file=sys.stderr)
        return 1
    singles = []
    for k, x in enumerate(xs):
        name = f"alone_{k + 1}"
        path = out / f"{name}.toml"
        path.write_text(case_text(head, capsule_lines, tail, name, [x]))
        rows, summary = run(args.binary, path, out / name)
        if rows is None:
            print(f"{name} failed: {summary.get('error')}", file=sys.stderr)
            return 1
        singles.append((rows, summary))
    t, p, sup, worst, mean = compare(train_rows, train_summary, singles)
    print(f"train of {len(xs)} at x = {[round(x * 1e3, 3) for x in xs]} mm, to t = {t[-1]:.3f} s:"
          f" ΔP(t) against the sum of the singles: largest relative difference {worst:.3e}, "
          f"mean {mean:.3e}")
    for k, (c, (_, s)) in enumerate(zip(train_summary["capsules"], singles)):
        alone = s["capsules"][0]["passages"]
        def peak(q):
            if q.get("peak_pressure_pa") is None:
                return "no peak (passage not complete)"
            return f"{q['peak_pressure_pa']:.6f} Pa at {q['peak_time_s']:.3f} s"

        for q, a in zip(c["passages"], alone):
            print(f"  capsule {k + 1}, throat at {q['throat_x_m'] * 1e3:.2f} mm: "
                  f"{peak(q)} in the train, {peak(a)} alone")
    (out / "train_throats.json").write_text(json.dumps(
        {"centres_m": xs, "largest_relative_difference": worst, "mean_relative_difference": mean},
        indent=1))
    if args.output:
        start = train_summary.get("startup_excluded_until_s") or 0.0
        figure(t, p, sup, train_summary["single_phase_pressure_pa"], start, len(xs), args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
