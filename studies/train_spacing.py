#!/usr/bin/python3
"""Capsule trains in a straight channel (issue 13, item 1): is the extra pressure of a train
the sum of its capsules' when each is alone (Lefebvre's finding for trains in tubes), and
below which spacing does that stop holding?

    /usr/bin/python3 studies/train_spacing.py [--capsules 3] [--spacings 0.62 0.7 ...] \\
        [--base cases/scenes/train.toml] [--out /tmp/train_spacing] [--binary target/release/capsule]

From the base case (its channel, mesh, fluid, flow, time, and its first ``[[capsule]]`` as the
capsule of every position) it writes, for each centre-to-centre spacing ``s`` (mm), the train
of ``--capsules`` capsules at ``x_k = x_1 + k·s`` and, for each of those positions, the capsule
alone; runs them all with the Rust fluid (``capsule run``); and prints the extra pressure
``ΔP_extra = ΔP − ΔP_single`` (``inlet_pressure_pa`` of ``timeseries.csv`` minus
``single_phase_pressure_pa`` of ``summary.json``) averaged over the second half of the run
(the shapes settle in ~0.4 s; the average removes the ±0.2 % wobble of the nodes crossing
cells), of the train against the sum of the isolated capsules', their ratio, and the smallest
gap between two capsules of the train over the run (from the per-capsule columns). A run that
fails is reported with its error. Writes ``OUT/train_spacing.json``.
"""

import argparse
import csv
import json
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def split_base(text):
    """(the text before the first [[capsule]], the first capsule table's lines without
    centre_x, the text from [time] on)."""
    a = text.index("[[capsule]]")
    b = text.index("[time]")
    first = text[a:].split("[[capsule]]")[1]
    lines = [ln for ln in first.splitlines()
             if ln.strip() and not ln.startswith("centre_x") and not ln.startswith("[")]
    return text[:a], lines, text[b:]


def case_text(head, capsule_lines, tail, name, centres):
    head = re.sub(r'^name = ".*"$', f'name = "{name}"', head, flags=re.M)
    body = "".join("[[capsule]]\n" + "\n".join(capsule_lines) + f"\ncentre_x = {x!r}\n\n"
                   for x in centres)
    return head + body + tail


def run(binary, case_path, out):
    r = subprocess.run([str(binary), "run", str(case_path), "--fluid", "rust", "--out", str(out),
                        "--force"], capture_output=True, text=True)
    summary = json.loads((out / "summary.json").read_text())
    if r.returncode != 0:
        return None, summary
    return list(csv.DictReader(open(out / "timeseries.csv"))), summary


def extra_pressure(rows, summary):
    p0 = summary["single_phase_pressure_pa"]
    end = float(rows[-1]["t_s"])
    tail = [float(r["inlet_pressure_pa"]) - p0 for r in rows[1:] if float(r["t_s"]) >= 0.5 * end]
    return sum(tail) / len(tail)


def smallest_gap(rows, n):
    if n < 2:
        return None
    return min(float(r[f"c{k + 1}_rear_x_m"]) - float(r[f"c{k}_front_x_m"])
               for r in rows for k in range(1, n))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default=str(REPO / "cases/scenes/train.toml"))
    ap.add_argument("--capsules", type=int, default=3)
    ap.add_argument("--spacings", type=float, nargs="+",
                    default=[0.62, 0.64, 0.68, 0.75, 0.9, 1.2, 1.5])
    ap.add_argument("--first", type=float, default=0.8, help="centre of the first capsule, mm")
    ap.add_argument("--out", default="/tmp/train_spacing")
    ap.add_argument("--binary", default=str(REPO / "target/release/capsule"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    head, capsule_lines, tail = split_base(Path(args.base).read_text())
    alone = {}

    def isolated(x):
        key = round(x, 12)
        if key not in alone:
            name = f"alone_{x * 1e3:.4f}mm"
            path = out / f"{name}.toml"
            path.write_text(case_text(head, capsule_lines, tail, name, [x]))
            rows, summary = run(args.binary, path, out / name)
            alone[key] = None if rows is None else extra_pressure(rows, summary)
            if rows is None:
                print(f"{name}: failed: {summary.get('error')}", file=sys.stderr)
        return alone[key]

    results = []
    print(f"{'s (mm)':>8} {'s/2a':>6} {'gap_min (µm)':>12} {'train (Pa)':>12} "
          f"{'Σ alone (Pa)':>12} {'ratio':>8}")
    for s in args.spacings:
        centres = [(args.first + k * s) * 1e-3 for k in range(args.capsules)]
        name = f"train_{args.capsules}_{s:.3f}mm"
        path = out / f"{name}.toml"
        path.write_text(case_text(head, capsule_lines, tail, name, centres))
        rows, summary = run(args.binary, path, out / name)
        singles = [isolated(x) for x in centres]
        radius = summary["settings"]["capsules"][0]["radius"]
        entry = {"spacing_m": s * 1e-3, "spacing_over_diameter": s * 1e-3 / (2 * radius),
                 "centres_m": centres, "alone_extra_pa": singles,
                 "error": summary.get("error")}
        if rows is not None and None not in singles:
            train = extra_pressure(rows, summary)
            total = sum(singles)
            entry.update(train_extra_pa=train, sum_alone_extra_pa=total, ratio=train / total,
                         smallest_gap_m=smallest_gap(rows, args.capsules))
            print(f"{s:8.3f} {entry['spacing_over_diameter']:6.3f} "
                  f"{entry['smallest_gap_m'] * 1e6:12.1f} {train:12.6e} {total:12.6e} "
                  f"{train / total:8.4f}")
        else:
            print(f"{s:8.3f}  failed: {summary.get('error_kind')}: {summary.get('error')}")
        results.append(entry)
    (out / "train_spacing.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
