"""The peak ΔP of the quasi-steady study scene (scene A, `cases/studies/fig3_quasi_steady.toml`)
with ``coupling.kink_correction = "field"`` (the Rust fluid's kink field in the membrane's
frame) on the diagonal ladder nx = 9·ny, 80·ny/9 membrane points, the quasi-interpolating
spline, against the sharp fluid's limit (docs/STUDIES.md §3, "The normal field's cost, and
two more levels").

    /usr/bin/python3 studies/accuracy/kink_field.py run --capsule target/release/capsule \\
        --base cases/studies/fig3_quasi_steady.toml --out results/kink_field \\
        --ny 9 18 27 36 54 [--jobs 2]
    /usr/bin/python3 studies/accuracy/kink_field.py report results/kink_field/ny=* \\
        [--reference 0.355537]

``report`` takes any run directories (their ``summary.json``: the peak and ``mesh.ny``) and
prints, coarse to fine, each run's error against the reference with the order between
neighbours, and for every three consecutive levels the observed order, the Richardson limit
and the grid convergence index of the finest (Roache, safety factor 1.25) computed from the
runs alone, so that the limit can be compared with the reference it did not use. The
reference is the sharp-interface fluid's h → 0 limit of the same scene (docs/STUDIES.md §3,
"A sharp reference": 0.355537 Pa, known to 6e-5), independent of the immersed boundary.
"""

import argparse
import concurrent.futures
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "stability"))
import runner  # noqa: E402
from directions import richardson3  # noqa: E402

END_S = 0.9
SHARP_LIMIT_PA = 0.355537
SAFETY = 1.25


def overrides(ny):
    """The ladder's level of ``ny`` cells across: nx = 9·ny, 80·ny/9 points."""
    return {"mesh.nx": 9 * ny, "mesh.ny": ny, "capsule.points": round(80 * ny / 9),
            "coupling.stream_spline": "quasi-interpolating",
            "coupling.kink_correction": "field", "time.end": END_S}


def run(args):
    base = runner.load_case(args.base)
    out = Path(args.out)

    def one(ny):
        return runner.run_case(args.capsule, base, overrides(ny), out / f"ny={ny}",
                               args.timeout)

    order = sorted(args.ny, reverse=True)  # the largest first, so that the jobs end together
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for ny, rec in zip(order, pool.map(one, order)):
            print(f"ny={ny}: {rec['class']}, peak {rec['peak_pressure_pa']} Pa, "
                  f"wall {rec['wall_time_s']} s", flush=True)
    return 0


class LadderError(ValueError):
    """A run directory that is not a complete run (the message names its file)."""


def levels(dirs):
    """(ny, peak) of each run directory, coarse to fine; :class:`LadderError` for one that is
    not a complete run."""
    out = []
    for d in dirs:
        path = Path(d) / "summary.json"
        try:
            s = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise LadderError(f"{path}: {e}: expected the summary of a `capsule run`")
        if not s.get("complete") or s.get("peak_pressure_pa") is None:
            raise LadderError(f"{path}: complete = {s.get('complete')}: expected a "
                              "complete run with a peak")
        out.append((s["settings"]["mesh"]["ny"], s["peak_pressure_pa"]))
    return sorted(out)


def triples(runs):
    """For each three consecutive levels: (the levels' ny, order, limit, GCI of the finest as
    a fraction), or the levels with ``None`` when the series has no order there."""
    out = []
    for k in range(len(runs) - 2):
        (n1, v1), (n2, v2), (n3, v3) = runs[k:k + 3]
        fit = richardson3([1 / n1, 1 / n2, 1 / n3], [v1, v2, v3])
        if fit is None:
            out.append(((n1, n2, n3), None))
            continue
        p, limit = fit
        gci = SAFETY * abs((v2 - v3) / v3) / ((n3 / n2) ** p - 1)
        out.append(((n1, n2, n3), (p, limit, gci)))
    return out


def report(args):
    runs = levels(args.dirs)
    ref = args.reference
    print(f"reference {ref:.6f} Pa")
    prev = None
    for ny, peak in runs:
        err = peak / ref - 1
        order = ""
        if prev is not None and err * prev[1] > 0:
            order = f", order {math.log(abs(prev[1] / err)) / math.log(ny / prev[0]):.2f}"
        print(f"  {9 * ny}x{ny}: peak {peak:.6f} Pa, error {100 * err:+.4f} %{order}")
        prev = (ny, err)
    for levels_, fit in triples(runs):
        name = "/".join(str(n) for n in levels_)
        if fit is None:
            print(f"  ny = {name}: no observed order (the differences change sign or the "
                  "order is outside 0.2-6)")
            continue
        p, limit, gci = fit
        print(f"  ny = {name}: order {p:.2f}, limit {limit:.6f} Pa "
              f"({100 * (limit / ref - 1):+.4f} % against the reference), "
              f"GCI of ny = {levels_[2]} {100 * gci:.4f} %")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--capsule", required=True)
    r.add_argument("--base", required=True)
    r.add_argument("--out", required=True)
    r.add_argument("--ny", type=int, nargs="+", required=True)
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--timeout", type=float, default=4 * 3600.0)
    p = sub.add_parser("report")
    p.add_argument("dirs", nargs="+")
    p.add_argument("--reference", type=float, default=SHARP_LIMIT_PA)
    args = ap.parse_args()
    try:
        return run(args) if args.cmd == "run" else report(args)
    except LadderError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
