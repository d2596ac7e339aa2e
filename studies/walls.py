#!/usr/bin/python3
"""The wall-profile scenes of docs/SCENES.md "Wall profiles": two cosine throats in series
against one, and an asymmetric pore from a wall table against the cosine.

    /usr/bin/python3 studies/walls.py --one ONE --two TWO --table TABLE -o docs/figures/walls.png

ONE, TWO, TABLE are run directories of `capsule run` for cases/studies/fig3_coarse_study.toml,
cases/scenes/two_throats.toml and cases/scenes/asymmetric_throat.toml. Printed: for each pore
of each run, the peak of ΔP while the capsule's centroid ((front + rear)/2) is in that pore
(after the start-up transient the run's summary excludes),
its time, and the extra pressure ΔP − ΔP_single-phase, so that a passage of the second throat
can be set against the first and against the single throat.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402

def passages(run_dir):
    """Per pore of the run's channel: the peak ΔP while the centroid is in it."""
    ts = cr.read_timeseries(run_dir)
    summary = cr.read_summary(run_dir)
    ch = cr.channel_of_run(run_dir)
    t, p = ts["t_s"], ts["inlet_pressure_pa"]
    centroid = 0.5 * (ts["front_x_m"] + ts["rear_x_m"])
    single = summary["single_phase_pressure_pa"]
    # The start-up transient of a run from rest, as the run's own peak excludes it.
    start = summary.get("startup_excluded_until_s") or 0.0
    out = []
    for k in range(ch.throats):
        inside = (centroid >= k * ch.period) & (centroid < (k + 1) * ch.period) & (t >= start)
        if not np.any(inside):
            continue
        i = int(np.argmax(np.where(inside, p, -np.inf)))
        out.append({"pore": k + 1, "peak_pa": float(p[i]), "t_s": float(t[i]),
                    "extra_pa": float(p[i] - single), "centroid_m": float(centroid[i]),
                    "complete": bool(i < len(t) - 1)})
    return {"channel": ch, "t": t, "p": p, "single": single, "passages": out,
            "summary": summary}


def report(name, r):
    s = r["summary"]
    print(f"{name}: single-phase ΔP {r['single']:.6f} Pa, blocking factor "
          f"{s['blocking_factor']:.4f}, area drift {s['area_drift']['final']:+.2e}, "
          f"{s['mean_coupling_iterations']:.2f} it./step")
    for q in r["passages"]:
        print(f"  pore {q['pore']}: peak {q['peak_pa']:.6f} Pa at t = {q['t_s']:.3f} s "
              f"(centroid {q['centroid_m'] * 1e3:.3f} mm), extra {q['extra_pa']:.6f} Pa"
              + ("" if q["complete"] else "  [at the last step: not a peak]"))


def figure(one, two, table, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    ch1, ch2, cht = one["channel"], two["channel"], table["channel"]
    x = np.linspace(0, ch2.length, 2000)
    ax[0].plot(x * 1e3, ch2.half_height(x) * 1e3, label="two throats (cosine, N = 2)")
    xt = np.linspace(0, cht.length, 1000)
    ax[0].plot(xt * 1e3, cht.half_height(xt) * 1e3, label="asymmetric pore (table)")
    rows = cht.wall.profile
    ax[0].plot(np.array(rows.x) * 1e3, np.array(rows.h) * 1e3, "k.", ms=4, label="its rows")
    ax[0].set(xlabel="x (mm)", ylabel="H(x) (mm)", title="a. walls", ylim=(0, 0.55))
    ax[0].legend(fontsize=8, loc="lower right")
    ax[1].plot(two["t"], two["p"], label="two throats")
    ax[1].plot(one["t"], one["p"] + one["single"], "--",
               label="one throat + one pore's ΔP_single")
    for q in two["passages"]:
        ax[1].plot(q["t_s"], q["peak_pa"], "kv", ms=5)
    ax[1].set(xlabel="t (s)", ylabel="ΔP (Pa)", title="b. two throats in series",
              ylim=(0.45, 0.65))
    ax[1].legend(fontsize=8)
    ax[2].plot(table["t"], table["p"], label="asymmetric pore")
    ax[2].plot(one["t"], one["p"], "--", label="cosine (Eq. 1)")
    ax[2].axhline(table["single"], color="C0", lw=0.8, ls=":")
    ax[2].axhline(one["single"], color="C1", lw=0.8, ls=":")
    ax[2].set(xlabel="t (s)", ylabel="ΔP (Pa)", title="c. a wall from a table", ylim=(0.1, 0.4))
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"written {out}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--one", required=True, type=Path)
    ap.add_argument("--two", required=True, type=Path)
    ap.add_argument("--table", required=True, type=Path)
    ap.add_argument("-o", "--output", type=Path)
    args = ap.parse_args(argv)
    try:
        runs = {k: passages(getattr(args, k)) for k in ("one", "two", "table")}
    except cr.ResultsError as e:
        print(f"walls.py: {e}", file=sys.stderr)
        return 2
    for k, r in runs.items():
        report(k, r)
    a, b = runs["two"]["passages"][:2] if len(runs["two"]["passages"]) > 1 else (None, None)
    if a and b:
        first = runs["one"]["passages"][0]["extra_pa"]
        print(f"extra pressure: first throat {a['extra_pa']:.6f} Pa ({a['extra_pa'] / first - 1:+.2e} "
              f"against the single throat), second {b['extra_pa']:.6f} Pa "
              f"({b['extra_pa'] / first - 1:+.2e}); single-phase: two pores / (2 × one) − 1 = "
              f"{runs['two']['single'] / (2 * runs['one']['single']) - 1:+.2e}")
    if args.output:
        figure(runs["one"], runs["two"], runs["table"], args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
