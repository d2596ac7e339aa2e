#!/usr/bin/python3
"""Fig. 4 of the paper: the inlet pressure ΔP(t) = p_in(t) − p_out for each Ca_s at Re = 1,
α = 0.1, ā = 1.63, with the single-phase pressure (the Ca_s → ∞ limit) as a black line.

    /usr/bin/python3 studies/fig4.py results/fig4_sweep -o docs/fig4.png
    /usr/bin/python3 studies/fig4.py SWEEP_DIR --single-phase results/single_phase -o fig4.png

SWEEP_DIR is what `capsule sweep cases/paper/fig4_sweep.toml` wrote: ``sweep.csv`` and
``runs/<run_id>/timeseries.csv``. If the sweep varies more than Ca_s, ``--select
radius_ratio=1.63 --select pre_inflation=0.1`` picks one curve family.

Printed, for the paper's claims (§3: "the lower the Ca_s, the higher the pressure peak";
the peak is reached "when the capsule tip reaches the minimum channel height"):
- per Ca_s: the peak ΔP and its time (from the run's summary: the start-up transient is
  excluded there), the time the front ``front_x_m`` reaches the throat x = L/2, their lag;
- whether the peak decreases monotonically with Ca_s, and the largest |lag|.
"""

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402


def select_rows(rows, selections, path):
    """Keep the rows whose column ending in KEY equals VALUE for every ``KEY=VALUE``."""
    for sel in selections:
        key, _, value = sel.partition("=")
        col = cr.column_ending(rows, key, path)
        rows = [r for r in rows if math.isclose(cr.number(r[col]), float(value), rel_tol=1e-12)]
        if not rows:
            raise cr.ResultsError(f"{path}: no run has {col} = {value}")
    return rows


def analyse(sweep_dir, selections=(), single_phase_dir=None):
    """The curves and the numbers behind Fig. 4 (a dict; see the module doc)."""
    sweep_dir = Path(sweep_dir)
    table = sweep_dir / "sweep.csv"
    rows = select_rows(cr.read_sweep_table(sweep_dir), selections, table)
    ca_col = cr.column_ending(rows, "capillary_number", table)
    swept = [c for c in rows[0] if "." in c and c != ca_col]
    for col in swept:
        if len({r[col] for r in rows}) > 1:
            raise cr.ResultsError(f"{table}: {col} varies too; pick one value with "
                                  f"--select {col.split('.')[-1]}=VALUE")
    rows = sorted(rows, key=lambda r: cr.number(r[ca_col]))
    curves, missing = [], []
    for row in rows:
        run_dir = sweep_dir / "runs" / row["run_id"]
        try:
            ts = cr.read_timeseries(run_dir)
        except cr.ResultsError as e:
            missing.append(f"{row['run_id']}: {e}")
            continue
        channel = cr.channel_of_run(run_dir)
        throat = channel.length / 2
        t_throat = (cr.crossing_time(ts["t_s"], ts["front_x_m"], throat)
                    if "front_x_m" in ts else None)
        peak, t_peak = cr.number(row["peak_pressure_pa"]), cr.number(row["peak_time_s"])
        curves.append({
            "run_id": row["run_id"],
            "capillary_number": cr.number(row[ca_col]),
            "t": ts["t_s"],
            "pressure": ts["inlet_pressure_pa"],
            "peak_pressure_pa": peak,
            "peak_time_s": t_peak,
            "front_at_throat_s": t_throat,
            "lag_s": (t_peak - t_throat) if t_throat is not None else math.nan,
            "single_phase_pressure_pa": cr.number(row.get("single_phase_pressure_pa", "")),
            "complete": row.get("complete") == "true",
        })
    singles = [c["single_phase_pressure_pa"] for c in curves
               if not math.isnan(c["single_phase_pressure_pa"])]
    single = {"pressure_pa": sum(singles) / len(singles) if singles else math.nan,
              "spread_pa": (max(singles) - min(singles)) if singles else math.nan,
              "t": None, "p": None}
    if single_phase_dir is not None:
        summary = cr.read_summary(single_phase_dir)
        if summary.get("single_phase_pressure_pa") is not None:
            single["pressure_pa"] = float(summary["single_phase_pressure_pa"])
        ts_path = Path(single_phase_dir) / "timeseries.csv"
        if ts_path.is_file():
            ts = cr.read_timeseries(single_phase_dir)
            single["t"], single["p"] = ts["t_s"], ts["inlet_pressure_pa"]
    peaks = [c["peak_pressure_pa"] for c in curves]
    lags = [abs(c["lag_s"]) for c in curves if not math.isnan(c["lag_s"])]
    if not curves:
        raise cr.ResultsError(f"{sweep_dir}: no run has a timeseries.csv: {'; '.join(missing)}")
    return {
        "curves": curves,
        "missing": missing,
        "single_phase": single,
        "peak_trend": cr.monotone(peaks),
        "peak_decreases_with_ca": cr.monotone(peaks) == -1,
        "max_abs_lag_s": max(lags) if lags else math.nan,
        "all_above_single_phase": all(p > single["pressure_pa"] for p in peaks
                                      if not math.isnan(p)),
    }


def ratio(a, b):
    return a / b if b not in (0.0,) and not math.isnan(b) else math.nan


def report(result):
    lines = ["Fig. 4: inlet pressure peak per Ca_s (peak from summary.json, start-up excluded)",
             f"{'Ca_s':>8} {'peak ΔP (Pa)':>13} {'t_peak (s)':>11} {'front at L/2 (s)':>17} "
             f"{'lag (s)':>9} {'f':>7}  complete"]
    sp = result["single_phase"]["pressure_pa"]
    for c in result["curves"]:
        t_th = c["front_at_throat_s"]
        lines.append(
            f"{c['capillary_number']:8.4g} {c['peak_pressure_pa']:13.6g} {c['peak_time_s']:11.4g} "
            f"{(f'{t_th:.4g}' if t_th is not None else 'never'):>17} {c['lag_s']:9.3g} "
            f"{ratio(sp, c['peak_pressure_pa']):7.4f}  {c['complete']}")
    for m in result["missing"]:
        lines.append(f"left out (no time series): {m}")
    lines.append(f"single-phase ΔP: {sp:.6g} Pa (spread over runs {result['single_phase']['spread_pa']:.2g} Pa)")
    trend = {1: "increases", -1: "decreases", 0: "is not monotone"}[result["peak_trend"]]
    lines.append(f"claim 'the lower Ca_s, the higher the peak': the peak {trend} with Ca_s -> "
                 f"{'holds' if result['peak_decreases_with_ca'] else 'DOES NOT hold'}")
    if math.isnan(result["max_abs_lag_s"]):
        lines.append("claim 'peak when the tip reaches the throat': not testable, the front "
                     "never reaches x = L/2 in these runs")
    else:
        lines.append(f"claim 'peak when the tip reaches the throat': largest "
                     f"|t_peak - t(front = L/2)| = {result['max_abs_lag_s']:.3g} s")
    lines.append(f"every peak above the single-phase pressure: {result['all_above_single_phase']}")
    return "\n".join(lines)


def plot(result, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    cmap = plt.get_cmap("viridis")
    n = len(result["curves"])
    for i, c in enumerate(result["curves"]):
        ax.plot(c["t"], c["pressure"], color=cmap(i / max(n - 1, 1)),
                label=f"$Ca_s$ = {c['capillary_number']:g}")
        ax.plot([c["peak_time_s"]], [c["peak_pressure_pa"]], "o", ms=3,
                color=cmap(i / max(n - 1, 1)))
    sp = result["single_phase"]
    if sp["t"] is not None:
        ax.plot(sp["t"], sp["p"], "k-", lw=1.5, label="single phase")
    elif not math.isnan(sp["pressure_pa"]):
        ax.axhline(sp["pressure_pa"], color="k", lw=1.5, label="single phase")
    peaks = [c["peak_pressure_pa"] for c in result["curves"] if not math.isnan(c["peak_pressure_pa"])]
    if peaks:  # the start-up spike (≈ 30× the steady value) would hide the curves
        ax.set_ylim(0, 1.15 * max(peaks + [sp["pressure_pa"]]))
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\Delta P = p_{in} - p_{out}$ (Pa)")
    ax.set_title(r"Inlet pressure, $Re$ = 1, $\alpha$ = 0.1, $\bar a$ = 1.63")
    ax.legend(fontsize=8)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep_dir", help="directory written by `capsule sweep`")
    parser.add_argument("-o", "--output", default="docs/fig4.png", help="PNG to write")
    parser.add_argument("--single-phase", help="run directory of the single-phase case")
    parser.add_argument("--select", action="append", default=[], metavar="KEY=VALUE",
                        help="keep the runs with this swept value (repeatable)")
    args = parser.parse_args(argv)
    try:
        result = analyse(args.sweep_dir, args.select, args.single_phase)
    except cr.ResultsError as e:
        print(f"fig4: {e}", file=sys.stderr)
        return 2
    print(report(result))
    plot(result, args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
