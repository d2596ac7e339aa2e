"""The mesh error of the peak ΔP split by direction (issue 10): the coarse Fig. 3 scene of
docs/STUDIES.md §3 on a grid of meshes nx × ny that refines one direction at a time, the
membrane points following the finer of the two spacings. The diagonal ladder of §3 refines
both at once, so it sees only the sum of the two directions' errors; here each direction's
error, its observed order and its limit are measured apart, and a model

    peak(nx, ny) = P + a·(81/nx)^p + b·(9/ny)^q

is fitted to every run (least squares in P, a, b for each (p, q) of a grid; the best pair):
P is the limit of both directions, with the fit's largest residual beside it.

    /usr/bin/python3 studies/accuracy/directions.py run --capsule /tmp/capsule-study \\
        --base cases/studies/fig3_coarse_study.toml --out results/directions [--jobs 2]
    /usr/bin/python3 studies/accuracy/directions.py report results/directions \\
        --figure docs/figures/accuracy_directions.png --table results/directions/table.md

Every run ends at ``END_S`` = 0.9 s, from rest, at dt = 1 ms, with the base case's sampling,
spreading and coupling (the code's defaults: stream-function sampling, adjoint spreading).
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

END_S = 0.9
# Rows of fixed ny refined in nx, columns of fixed nx refined in ny, and their crossings.
GRID = sorted({(nx, 27) for nx in (41, 81, 122, 162, 243, 486)}
              | {(81, ny) for ny in (9, 18, 27, 36, 54, 81)}
              | {(162, ny) for ny in (18, 27, 36, 54)}
              | {(243, ny) for ny in (9, 18, 27, 36, 54)})
BASE_NX, BASE_NY, BASE_POINTS = 81, 9, 80
# The points check: fewer and more membrane points than `points_for` on three meshes, to show
# that the grid's runs do not depend on the points (the peak must not move when they double).
POINTS_CHECK = [(81, 27, 80), (81, 27, 120), (81, 27, 480), (81, 54, 160), (81, 54, 240),
                (81, 54, 960), (243, 27, 120), (243, 27, 480)]


def points_for(nx, ny):
    """Membrane points on the half ring: the base's 80 on 81×9, refined with the finer of the
    two directions (spacing ≈ 0.6 of the smallest cell, as in the §3 ladder)."""
    return round(BASE_POINTS * max(nx / BASE_NX, ny / BASE_NY))


def run_id(nx, ny, points=None):
    return f"mesh={nx}x{ny}_pts={points or points_for(nx, ny)}"


def run(args):
    base = runner.load_case(args.base)
    out = Path(args.out)
    path = out / "results.json"
    records = json.loads(path.read_text()) if path.is_file() else []
    done = {r["run"] for r in records if r["class"] in ("converged", "recovered")}
    runs = [(nx, ny, points_for(nx, ny)) for nx, ny in GRID] + POINTS_CHECK
    todo = [m for m in dict.fromkeys(runs) if run_id(*m) not in done]
    # The largest first, so that two jobs end together.
    todo.sort(key=lambda m: -m[0] * m[1])

    def one(mesh):
        nx, ny, points = mesh
        ov = {"mesh.nx": nx, "mesh.ny": ny, "capsule.points": points, "time.end": END_S}
        rec = runner.run_case(args.capsule, base, ov, out / run_id(nx, ny, points),
                              args.timeout)
        rec["nx"], rec["ny"], rec["points"] = nx, ny, points
        return rec

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for rec in pool.map(one, todo):
            print(f"{rec['run']:28s} {rec['class']:10s} peak {rec['peak_pressure_pa']} "
                  f"wall {rec['wall_time_s']}", flush=True)
            records = [r for r in records if r["run"] != rec["run"]] + [rec]
            path.write_text(json.dumps(records, indent=1))
    return 0


def richardson3(h, v):
    """Observed order and limit of three values ``v`` at sizes ``h`` (coarse to fine, any
    ratios): ``v = P + c·h^p`` through the three. ``None`` when the differences change sign
    (oscillatory: no order) or the order leaves (0.2, 6)."""
    (h1, h2, h3), (v1, v2, v3) = h, v
    d1, d2 = v1 - v2, v2 - v3
    if d1 == 0 or d2 == 0 or (d1 > 0) != (d2 > 0):
        return None

    def mismatch(p):
        return (h2 ** p - h3 ** p) / (h1 ** p - h2 ** p) - d2 / d1

    lo, hi = 0.2, 6.0
    if mismatch(lo) * mismatch(hi) > 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mismatch(lo) * mismatch(mid) <= 0:
            hi = mid
        else:
            lo = mid
    p = 0.5 * (lo + hi)
    c = d2 / (h2 ** p - h3 ** p)
    return p, v3 - c * h3 ** p


def fit(runs, orders=None):
    """The model of the module doc over ``runs`` = [(nx, ny, peak)]: the (p, q) of the grid
    ``orders`` with the least squared residual, and P, a, b, the largest |residual|."""
    import numpy as np

    orders = orders or [0.25 + 0.05 * k for k in range(76)]  # 0.25 … 4.0
    nx = np.array([r[0] for r in runs], float)
    ny = np.array([r[1] for r in runs], float)
    y = np.array([r[2] for r in runs], float)
    best = None
    for p in orders:
        for q in orders:
            A = np.column_stack([np.ones_like(y), (BASE_NX / nx) ** p, (BASE_NY / ny) ** q])
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            res = y - A @ coef
            ss = float(res @ res)
            if best is None or ss < best["ss"]:
                best = {"ss": ss, "p": p, "q": q, "P": float(coef[0]), "a": float(coef[1]),
                        "b": float(coef[2]), "max_residual": float(np.abs(res).max())}
    return best


def ok(records, grid=True):
    """The completed runs of the grid (``grid``: those with `points_for`'s points), or all."""
    return [r for r in records if r["class"] in ("converged", "recovered")
            and r.get("peak_pressure_pa") is not None
            and (not grid or r.get("points", points_for(r["nx"], r["ny"]))
                 == points_for(r["nx"], r["ny"]))]


def lines_of(records, fixed, value):
    """``{value of the fixed key: [(other size, peak, record)]}`` sorted coarse to fine."""
    other = "ny" if fixed == "nx" else "nx"
    out = {}
    for r in ok(records):
        out.setdefault(r[fixed], []).append((r[other], r["peak_pressure_pa"], r))
    return {k: sorted(v) for k, v in sorted(out.items()) if len(v) >= value}


def report(args):
    records = json.loads((Path(args.dir) / "results.json").read_text())
    good = ok(records)
    model = fit([(r["nx"], r["ny"], r["peak_pressure_pa"]) for r in good])
    P = model["P"]
    text = [f"Fit of peak = P + a·(81/nx)^p + b·(9/ny)^q to {len(good)} runs: "
            f"P = {P:.6f} Pa, a = {model['a']:+.6f} Pa (p = {model['p']:.2f}), "
            f"b = {model['b']:+.6f} Pa (q = {model['q']:.2f}); largest residual "
            f"{model['max_residual']:.1e} Pa ({model['max_residual'] / P:.1e} of P).", ""]
    text += ["| mesh | points | peak ΔP (Pa) | vs P | x part a·(81/nx)^p | y part b·(9/ny)^q "
             "| mean iter. | wall (s) |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(good, key=lambda r: (r["nx"], r["ny"])):
        xp = model["a"] * (BASE_NX / r["nx"]) ** model["p"] / P
        yp = model["b"] * (BASE_NY / r["ny"]) ** model["q"] / P
        text.append(f"| {r['nx']}×{r['ny']} | {points_for(r['nx'], r['ny'])} | "
                    f"{r['peak_pressure_pa']:.6f} | {r['peak_pressure_pa'] / P - 1:+.2e} | "
                    f"{xp:+.2e} | {yp:+.2e} | {r['mean_coupling_iterations']:.2f} | "
                    f"{r['wall_time_s']:.1f} |")
    text.append("")
    for fixed, name, size in (("nx", "ny", "Hs/ny"), ("ny", "nx", "L/nx")):
        for k, line in lines_of(records, fixed, 3).items():
            h = [1.0 / s for s, _, _ in line[-3:]]
            v = [pk for _, pk, _ in line[-3:]]
            rr = richardson3(h, v)
            sizes = ", ".join(f"{s}" for s, _, _ in line[-3:])
            if rr is None:
                text.append(f"- {fixed} = {k}, {name} = {sizes}: no monotone convergence "
                            f"(no order)")
            else:
                text.append(f"- {fixed} = {k}, {name} = {sizes}: observed order {rr[0]:.2f} "
                            f"in {size}, limit {rr[1]:.6f} Pa")
    text += ["", "Points check (the grid's points are `points_for`):", "",
             "| mesh | points | peak ΔP (Pa) | vs the grid's run |", "|---|---|---|---|"]
    grid_peak = {(r["nx"], r["ny"]): r["peak_pressure_pa"] for r in good}
    for r in sorted(ok(records, grid=False), key=lambda r: (r["nx"], r["ny"], r["points"])):
        if (r["nx"], r["ny"], r["points"]) not in POINTS_CHECK:
            continue
        ref = grid_peak.get((r["nx"], r["ny"]))
        rel = f"{r['peak_pressure_pa'] / ref - 1:+.1e}" if ref else "—"
        text.append(f"| {r['nx']}×{r['ny']} | {r['points']} (grid: "
                    f"{points_for(r['nx'], r['ny'])}) | {r['peak_pressure_pa']:.6f} | {rel} |")
    out = "\n".join(text) + "\n"
    print(out)
    if args.table:
        Path(args.table).write_text(out)
    if args.figure:
        plot(records, model, args.figure, args.load)
    return 0


# The space reference of docs/STUDIES.md §3 (the diagonal ladder's Richardson limit), drawn
# for comparison: this study measures how far it can be trusted.
DIAGONAL_REFERENCE_PA = 0.355483


def plot(records, model, path, load):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for k, line in lines_of(records, "nx", 2).items():
        ax.plot([s for s, _, _ in line], [pk for _, pk, _ in line], "o-", label=f"nx = {k}")
    for k, line in lines_of(records, "ny", 2).items():
        bx.plot([s for s, _, _ in line], [pk for _, pk, _ in line], "s-", label=f"ny = {k}")
    for a, name in ((ax, "ny (cells between the axis and the wall)"), (bx, "nx (cells along L)")):
        a.axhline(DIAGONAL_REFERENCE_PA, color="k", lw=0.8, ls="--",
                  label="§3 reference (diagonal ladder)")
        a.set_xscale("log")
        a.set_xlabel(name)
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax.set_ylabel("peak ΔP (Pa)")
    ax.set_title("refining across the channel")
    bx.set_title("refining along the channel")
    fig.suptitle(f"Coarse Fig. 3 scene, peak ΔP to 0.9 s, dt = 1 ms ({load})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--capsule", default="target/release/capsule")
    r.add_argument("--base", default="cases/studies/fig3_coarse_study.toml")
    r.add_argument("--out", default="results/directions")
    r.add_argument("--timeout", type=float, default=3600.0)
    r.add_argument("--jobs", type=int, default=1)
    p = sub.add_parser("report")
    p.add_argument("dir")
    p.add_argument("--table", default="")
    p.add_argument("--figure", default="")
    p.add_argument("--load", default="")
    args = ap.parse_args(argv)
    return run(args) if args.cmd == "run" else report(args)


if __name__ == "__main__":
    sys.exit(main())
