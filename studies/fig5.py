#!/usr/bin/python3
"""Fig. 5 of the paper: the blocking factor f = ΔP_single-phase / max ΔP_capsule against
Ca_s, one curve per capsule radius ā = a/H0 and pre-inflation α, at Re = 1.

    /usr/bin/python3 studies/fig5.py results/fig5_sweep -o docs/fig5.png

SWEEP_DIR is what `capsule sweep cases/paper/fig5_sweep.toml` wrote; only its
``sweep.csv`` is read (columns ending in ``capillary_number``, ``radius_ratio``,
``pre_inflation``, and ``blocking_factor``, or ``single_phase_pressure_pa`` and
``peak_pressure_pa`` to form it). A key the sweep does not vary is one group.

Printed, for the paper's claims (§3): "for a given ā and α, the lower Ca_s, the lower the
factor f" and "for a given Ca_s and α, the larger the capsule, the lower the factor f"; and
the trend of f with α at given Ca_s and ā (the paper shows it without stating it):
- the table f(Ca_s, ā, α);
- for each family, whether f is strictly monotone, and how many families follow each claim.
"""

import argparse
import itertools
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402


def _optional_column(rows, suffix, path):
    try:
        return cr.column_ending(rows, suffix, path)
    except cr.ResultsError:
        if any(c.endswith(suffix) for c in rows[0]):
            raise
        return None


def blocking_factor(row):
    f = cr.number(row.get("blocking_factor", ""))
    if math.isnan(f):
        single = cr.number(row.get("single_phase_pressure_pa", ""))
        peak = cr.number(row.get("peak_pressure_pa", ""))
        if not math.isnan(single) and not math.isnan(peak) and peak != 0:
            f = single / peak
    return f


def trends(points, vary, fixed):
    """For each value of the ``fixed`` keys: the trend (+1, −1, 0) of f as ``vary`` grows."""
    def key(p):  # a key the sweep does not vary is nan: one group, compared as None
        return tuple(None if math.isnan(p[k]) else p[k] for k in fixed)

    out = {}
    groups = sorted({key(p) for p in points}, key=lambda g: tuple(math.inf if v is None else v for v in g))
    for g in groups:
        family = sorted((p for p in points if key(p) == g), key=lambda p: p[vary])
        if len(family) >= 2:
            out[g] = cr.monotone([p["f"] for p in family])
    return out


def analyse(sweep_dir):
    sweep_dir = Path(sweep_dir)
    table = sweep_dir / "sweep.csv"
    rows = cr.read_sweep_table(sweep_dir)
    ca_col = cr.column_ending(rows, "capillary_number", table)
    a_col = _optional_column(rows, "radius_ratio", table)
    alpha_col = _optional_column(rows, "pre_inflation", table)
    points, left_out = [], []
    for row in rows:
        f = blocking_factor(row)
        if math.isnan(f):
            left_out.append(f"{row['run_id']}: no blocking factor ({row.get('error') or 'no peak'})")
            continue
        points.append({
            "run_id": row["run_id"],
            "ca": cr.number(row[ca_col]),
            "a_bar": cr.number(row[a_col]) if a_col else math.nan,
            "alpha": cr.number(row[alpha_col]) if alpha_col else math.nan,
            "f": f,
        })
    if not points:
        raise cr.ResultsError(f"{table}: no run has a blocking factor: {'; '.join(left_out)}")
    vs_ca = trends(points, "ca", ("a_bar", "alpha"))
    vs_a = trends(points, "a_bar", ("ca", "alpha")) if a_col else {}
    vs_alpha = trends(points, "alpha", ("ca", "a_bar")) if alpha_col else {}

    def tally(t):
        return {"increasing": sum(v == 1 for v in t.values()),
                "decreasing": sum(v == -1 for v in t.values()),
                "neither": sum(v == 0 for v in t.values())}

    return {
        "points": points,
        "left_out": left_out,
        "f_vs_ca": vs_ca,
        "f_vs_a_bar": vs_a,
        "f_vs_alpha": vs_alpha,
        "tally_ca": tally(vs_ca),
        "tally_a_bar": tally(vs_a),
        "tally_alpha": tally(vs_alpha),
        # The paper's two stated claims, over every family the sweep has.
        "f_increases_with_ca": bool(vs_ca) and all(v == 1 for v in vs_ca.values()),
        "f_decreases_with_a_bar": bool(vs_a) and all(v == -1 for v in vs_a.values()),
    }


def report(result):
    word = {1: "increasing", -1: "decreasing", 0: "NOT monotone"}
    lines = ["Fig. 5: blocking factor f = ΔP_single / max ΔP_capsule",
             f"{'ā':>6} {'α':>7} {'Ca_s':>8} {'f':>9}  run"]
    for p in sorted(result["points"], key=lambda p: (p["a_bar"], p["alpha"], p["ca"])):
        lines.append(f"{p['a_bar']:6.4g} {p['alpha']:7.4g} {p['ca']:8.4g} {p['f']:9.5f}  {p['run_id']}")
    for m in result["left_out"]:
        lines.append(f"left out: {m}")
    g = lambda v: "base" if v is None else f"{v:g}"  # noqa: E731
    for (a, al), v in result["f_vs_ca"].items():
        lines.append(f"f vs Ca_s at ā = {g(a)}, α = {g(al)}: {word[v]}")
    for (ca, al), v in result["f_vs_a_bar"].items():
        lines.append(f"f vs ā at Ca_s = {g(ca)}, α = {g(al)}: {word[v]}")
    for (ca, a), v in result["f_vs_alpha"].items():
        lines.append(f"f vs α at Ca_s = {g(ca)}, ā = {g(a)}: {word[v]}")
    t = result["tally_ca"]
    lines.append(f"claim 'the lower Ca_s, the lower f': {t['increasing']} of {sum(t.values())} "
                 f"families -> {'holds' if result['f_increases_with_ca'] else 'DOES NOT hold'}")
    t = result["tally_a_bar"]
    if sum(t.values()):
        lines.append(f"claim 'the larger the capsule, the lower f': {t['decreasing']} of "
                     f"{sum(t.values())} families -> "
                     f"{'holds' if result['f_decreases_with_a_bar'] else 'DOES NOT hold'}")
    t = result["tally_alpha"]
    if sum(t.values()):
        lines.append(f"f vs α: increasing in {t['increasing']}, decreasing in {t['decreasing']}, "
                     f"neither in {t['neither']} of {sum(t.values())} families")
    return "\n".join(lines)


def compare(result, other):
    """f of the runs both sweeps have (same Ca_s, ā, α), e.g. the paper mesh against a coarse
    mesh: lines of both f and their relative difference, and the largest one."""
    key = lambda p: (p["ca"], p["a_bar"], p["alpha"])  # noqa: E731
    theirs = {key(p): p["f"] for p in other["points"]}
    lines, worst = [f"{'ā':>6} {'α':>7} {'Ca_s':>8} {'f':>9} {'f other':>9} {'rel. diff':>10}"], []
    for p in sorted(result["points"], key=lambda p: (p["a_bar"], p["alpha"], p["ca"])):
        if key(p) in theirs:
            d = theirs[key(p)] / p["f"] - 1
            worst.append((abs(d), p["run_id"]))
            lines.append(f"{p['a_bar']:6.4g} {p['alpha']:7.4g} {p['ca']:8.4g} {p['f']:9.5f} "
                         f"{theirs[key(p)]:9.5f} {d:+10.2e}")
    if worst:
        d, run = max(worst)
        lines.append(f"{len(worst)} runs in both; largest relative difference {d:.2e} ({run})")
    else:
        lines.append("no run in both sweeps")
    return "\n".join(lines)


def plot(result, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = result["points"]
    a_values = sorted({p["a_bar"] for p in points}, key=lambda v: (math.isnan(v), v))
    alpha_values = sorted({p["alpha"] for p in points}, key=lambda v: (math.isnan(v), v))
    colours = plt.get_cmap("tab10")
    styles = ["-", "--", ":", "-."]
    markers = ["o", "s", "^", "D"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for (i, a), (j, al) in itertools.product(enumerate(a_values), enumerate(alpha_values)):
        same = lambda x, y: (math.isnan(x) and math.isnan(y)) or x == y  # noqa: E731
        family = sorted((p for p in points if same(p["a_bar"], a) and same(p["alpha"], al)),
                        key=lambda p: p["ca"])
        if not family:
            continue
        label = ", ".join(s for s in (
            f"$\\bar a$ = {a:g}" if not math.isnan(a) else "",
            f"$\\alpha$ = {al:g}" if not math.isnan(al) else "") if s) or "sweep"
        ax.plot([p["ca"] for p in family], [p["f"] for p in family],
                color=colours(i % 10), ls=styles[j % 4], marker=markers[j % 4], ms=4, label=label)
    ax.set_xscale("log")
    cas = sorted({p["ca"] for p in points})
    ax.set_xticks(cas, [f"{c:g}" for c in cas])
    ax.minorticks_off()
    ax.set_xlabel(r"$Ca_s$")
    ax.set_ylabel(r"blocking factor $f$")
    ax.set_title(r"$f = \Delta P_{single} / \max \Delta P_{capsule}$, $Re$ = 1")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep_dir", help="directory written by `capsule sweep`")
    parser.add_argument("-o", "--output", default="docs/fig5.png", help="PNG to write")
    parser.add_argument("--compare", metavar="OTHER_SWEEP_DIR",
                        help="also print f against another sweep of the same grid (e.g. a "
                             "coarser mesh)")
    args = parser.parse_args(argv)
    try:
        result = analyse(args.sweep_dir)
        other = analyse(args.compare) if args.compare else None
    except cr.ResultsError as e:
        print(f"fig5: {e}", file=sys.stderr)
        return 2
    print(report(result))
    if other:
        print(f"\nagainst {args.compare}:")
        print(compare(result, other))
    plot(result, args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
