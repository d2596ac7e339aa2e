"""Maps of the stability study (studies/stability/stability.py) and its Markdown table.

    /usr/bin/python3 studies/stability/plot_stability.py results/stability -o docs/figures \\
        [--load "2 cores, load ~3"] [--table results/stability/table.md]

Writes ``stability_lines.png`` (one strip per one-at-a-time line) and ``stability_plane.png``
(Ca_s × dt per coupling scheme, with the explicit-membrane estimate
dt = (8/π) μ Δx / K, K = 2 G_s / (1 − ν), G_s = μ V̄ / Ca_s, drawn for the smallest and the
largest cell of the mesh).
"""

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import runner  # noqa: E402

COLOURS = {"converged": "tab:green", "recovered": "gold", "failed": "tab:red",
           "rejected": "tab:gray", "timeout": "black", "silent-nan": "magenta"}
SHORT = {"point outside (wall/axis)": "out", "point outside (outlet)": "exit",
         "coupling diverged": "div", "non-finite": "NaN", "not converged": "nconv",
         "not converged in max iterations": "iter", "linear solve failed": "lin",
         "fluid gone": "gone"}


def short(rec):
    """Cell label of a failure: its abbreviation, with `*` if the step was retried first."""
    if rec["class"] == "rejected":
        return "inval"
    kind, _, retried = rec["failure"].partition(" (after")
    return SHORT.get(kind, kind[:6]) + ("*" if retried else "")


def explicit_dt(ca, mu=1e-3, v=1e-3, nu=0.499, dx=(4.5e-3 / 81, 0.215e-3 / 9)):
    k = 2 * (mu * v / ca) / (1 - nu)
    return [(8 / math.pi) * mu * d / k for d in dx]


def plot_lines(records, path, note):
    groups = sorted({r["group"] for r in records if r["group"].startswith("line_")})
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 1.25 * len(groups) + 0.8))
    for ax, g in zip(axes, groups):
        rs = [r for r in records if r["group"] == g]
        key = rs[0]["run"].split("=")[0]
        labels = [r["run"].split("=", 1)[1] for r in rs]
        for i, r in enumerate(rs):
            ax.scatter([i], [0], s=160, c=COLOURS[r["class"]], edgecolors="k")
            txt = short(r) if r["class"] not in ("converged", "recovered") else (
                f"{r['rejected_steps']} rej" if r["class"] == "recovered" else "")
            ax.annotate(txt, (i, 0), xytext=(0, -16), textcoords="offset points",
                        ha="center", fontsize=7)
        ax.set_xticks(range(len(rs)))
        ax.set_xticklabels(labels, fontsize=8)
        ax.set_yticks([])
        ax.set_ylim(-1, 1)
        ax.set_xlim(-0.6, len(rs) - 0.4)
        ax.set_ylabel(key, rotation=0, ha="right", va="center", fontsize=9)
    handles = [plt.Line2D([], [], marker="o", ls="", mfc=c, mec="k", label=k)
               for k, c in COLOURS.items()]
    fig.legend(handles=handles, loc="upper center", ncol=6, fontsize=8)
    fig.suptitle(f"one-at-a-time lines through coarse Fig. 3 (81×9, 80 pts). {note}",
                 fontsize=8, y=0.005, va="bottom")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_plane(records, path, note):
    rs = [r for r in records if r["group"] == "plane"]
    schemes = sorted({r["overrides"]["coupling.scheme"] for r in rs})
    cas = sorted({r["overrides"]["capsule.capillary_number"] for r in rs})
    dts = sorted({r["overrides"]["time.dt"] for r in rs})
    fig, axes = plt.subplots(1, len(schemes), figsize=(4.2 * len(schemes), 4.2), sharey=True)
    for ax, s in zip(axes, schemes):
        for r in rs:
            if r["overrides"]["coupling.scheme"] != s:
                continue
            i = cas.index(r["overrides"]["capsule.capillary_number"])
            j = dts.index(r["overrides"]["time.dt"])
            ax.scatter([i], [j], s=420, marker="s", c=COLOURS[r["class"]], edgecolors="k")
            if r["class"] == "recovered":
                txt = f"{r['rejected_steps']}r"
            elif r["class"] == "converged":
                it = r.get("mean_coupling_iterations")
                txt = f"{it:.1f}" if it is not None else ""
            else:
                txt = short(r)
            ax.annotate(txt, (i, j), ha="center", va="center", fontsize=7)
        # explicit estimate, interpolated onto the log-spaced index axes
        xs = [i for i in range(len(cas))]
        for k, ls in ((0, "--"), (1, ":")):
            ys = [math.log10(explicit_dt(c)[k]) for c in cas]
            ld = [math.log10(d) for d in dts]
            yj = [_interp_index(y, ld) for y in ys]  # dts are not evenly log-spaced
            ax.plot(xs, yj, "b" + ls, lw=1,
                    label="(8/π)μΔx/K, Δx " + ("max" if k == 0 else "min"))
        ax.set_xticks(range(len(cas)))
        ax.set_xticklabels([f"{c:g}" for c in cas], fontsize=8)
        ax.set_yticks(range(len(dts)))
        ax.set_yticklabels([f"{d:g}" for d in dts], fontsize=8)
        ax.set_ylim(-0.6, len(dts) - 0.4)
        ax.set_xlabel("Ca_s")
        ax.set_title(s)
    axes[0].set_ylabel("dt (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=2)
    fig.suptitle("Ca_s × dt × scheme on coarse Fig. 3 (81×9, 80 pts); cell text: mean coupling "
                 f"iterations, 'Nr' rejected steps, failure. {note}", fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _interp_index(y, ld):
    if y <= ld[0]:
        return (y - ld[0]) / (ld[1] - ld[0])
    for j in range(len(ld) - 1):
        if y <= ld[j + 1]:
            return j + (y - ld[j]) / (ld[j + 1] - ld[j])
    return len(ld) - 1 + (y - ld[-1]) / (ld[-1] - ld[-2])


def table(records):
    lines = ["| group | run | class | failure | steps (rej.) | t reached / end (s) | "
             "mean/max iterations | area drift max | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        it = (f"{r['mean_coupling_iterations']:.2f} / {r['max_coupling_iterations']}"
              if r.get("mean_coupling_iterations") is not None else "")
        drift = (f"{r['area_drift_max_abs']:.2e}" if r.get("area_drift_max_abs") is not None
                 else "")
        steps = f"{r['steps']} ({r['rejected_steps']})" if r.get("steps") is not None else ""
        t = f"{r['t_s']:.4g} / {r['end_s']:.4g}" if r.get("t_s") is not None else \
            f"– / {r['end_s']:.4g}"
        wall = f"{r['wall_time_s']:.2f}" if r.get("wall_time_s") is not None else ""
        lines.append(f"| {r['group']} | {r['run']} | {r['class']} | {r['failure']} | {steps} |"
                     f" {t} | {it} | {drift} | {wall} |")
    return "\n".join(lines) + "\n"


def cell(r):
    """Markdown cell of a run: class letter, then mean iterations, rejected steps or failure."""
    if r["class"] == "converged":
        return f"ok {r['mean_coupling_iterations']:.1f}"
    if r["class"] == "recovered":
        return f"rec {r['mean_coupling_iterations']:.1f}, {r['rejected_steps']} rej"
    return f"**{r['class']}**: {r['failure']}"


def grid_tables(records):
    """The Ca_s × dt plane as one Markdown grid per scheme, and the lines as one row each."""
    out = []
    rs = [r for r in records if r["group"] == "plane"]
    cas = sorted({r["overrides"]["capsule.capillary_number"] for r in rs})
    dts = sorted({r["overrides"]["time.dt"] for r in rs})
    for s in sorted({r["overrides"]["coupling.scheme"] for r in rs}):
        out.append(f"\n**{s}** (rows dt in s, columns Ca_s; `ok N`: converged with N mean "
                   "coupling iterations; `rec`: recovered)\n")
        out.append("| dt \\ Ca_s | " + " | ".join(f"{c:g}" for c in cas) + " |")
        out.append("|---" * (len(cas) + 1) + "|")
        for dt in dts:
            row = []
            for c in cas:
                hit = [r for r in rs if r["overrides"]["coupling.scheme"] == s
                       and r["overrides"]["time.dt"] == dt
                       and r["overrides"]["capsule.capillary_number"] == c]
                row.append(cell(hit[0]) if hit else "")
            out.append(f"| {dt:g} | " + " | ".join(row) + " |")
    out.append("\n**Lines** through the base (Ca_s = 0.06, dt = 1 ms, α = 0.1, ā = 1.63, Re = 1, "
               "the base's iqn-imvj, stream-function sampling)\n")
    out.append("| parameter | value: result |")
    out.append("|---|---|")
    for g in sorted({r["group"] for r in records if r["group"].startswith("line_")}):
        items = [f"{r['run'].split('=', 1)[1]}: {cell(r)}" for r in records if r["group"] == g]
        out.append(f"| {g[5:]} | " + "; ".join(items) + " |")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results")
    ap.add_argument("-o", "--out", default="docs/figures")
    ap.add_argument("--load", default="")
    ap.add_argument("--table", default="")
    args = ap.parse_args(argv)
    records = json.loads((Path(args.results) / "results.json").read_text())
    for r in records:  # name failures by kind with the current names of runner.failure_kind
        if r["class"] == "failed" and r.get("error_kind"):
            r["failure"] = runner.failure_kind({
                "error_kind": r["error_kind"], "error_attempts": r.get("error_attempts"),
                "error_point_m": r.get("error_point_m"),
                "settings": {"channel": {"length": r.get("length_m")}}})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plot_lines(records, out / "stability_lines.png", args.load)
    plot_plane(records, out / "stability_plane.png", args.load)
    if args.table:
        Path(args.table).write_text(grid_tables(records) + "\n" + table(records))
    return 0


if __name__ == "__main__":
    sys.exit(main())
