#!/usr/bin/python3
"""Fig. 3 of the paper: the membrane (and, when the run wrote them, the pressure field) at
t ≈ 0.001, 0.83 and 2.0 s (the paper's 0.001, 0.83, 1.999 s), Re = 1, Ca_s = 0.06,
α = 0.1, ā = 1.63, in the channel of Eq. 1, mirrored about the symmetry plane y = 0.

    /usr/bin/python3 studies/fig3.py results/fig3 -o docs/fig3.png
    /usr/bin/python3 studies/fig3.py RUN_DIR --times 0.001 0.83 1.999 -o fig3.png

RUN_DIR is what `capsule run cases/paper/fig3.toml` wrote: ``membrane/membrane_NNNNNN.csv``
(NNNNNN: the step; its time from ``timeseries.csv``), ``summary.json`` (the channel, from
its ``settings``) and, if present, ``fields/*.vtu`` (ASCII, point data ``p``).

Printed per snapshot (the paper's description: the capsule "moves towards the throat and
deforms", the pressure peaks when its tip reaches the throat x = L/2): the time, the front,
rear and centroid x, the front's distance to the throat, the half-height of the capsule, the
deformation D = (ℓx − ℓy)/(ℓx + ℓy), the smallest gap to the wall and the enclosed area
relative to the first snapshot shown.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402

PAPER_TIMES = (0.001, 0.83, 2.0)


def shape_numbers(x, y, channel):
    """Geometry of the half membrane (upper half, both ends on y = 0), for the full capsule."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    # Shoelace over the half outline closed along the axis: the full area is twice it.
    xc, yc = np.append(x, x[0]), np.append(y, y[0])
    cross = xc[:-1] * yc[1:] - xc[1:] * yc[:-1]
    half_area = 0.5 * cross.sum()
    centroid_x = ((xc[:-1] + xc[1:]) * cross).sum() / (6 * half_area)
    front, rear, height = x.max(), x.min(), y.max()
    lx, ly = front - rear, 2 * height
    return {
        "area_m2": 2 * abs(half_area),
        "centroid_x_m": float(centroid_x),
        "front_x_m": float(front),
        "rear_x_m": float(rear),
        "half_height_m": float(height),
        "deformation": float((lx - ly) / (lx + ly)),
        "front_to_throat_m": float(front - channel.length / 2),
        "min_wall_gap_m": float(np.min(channel.half_height(x) - np.abs(y))),
    }


def analyse(run_dir, times=PAPER_TIMES, channel=None):
    run_dir = Path(run_dir)
    channel = channel or cr.channel_of_run(run_dir)
    snapshots = cr.membrane_snapshots(run_dir)
    if not snapshots:
        raise cr.ResultsError(f"{run_dir}/membrane: no membrane_NNNNNN.csv snapshots")
    ts = cr.read_timeseries(run_dir)
    snap_times = np.array([cr.time_of_step(ts, step) for step, _ in snapshots])
    fields = cr.field_files(run_dir)
    # A field's time: its TimeValue, else the step in its name looked up in the time series.
    field_times = np.array([t if (t := cr.vtu_time(path)) is not None else cr.time_of_step(ts, step)
                            for step, path in fields]) if fields else None
    shown = []
    for wanted in times:
        k = int(np.argmin(np.abs(snap_times - wanted)))
        step, path = snapshots[k]
        m = cr.read_membrane(path)
        entry = {"wanted_s": wanted, "t_s": float(snap_times[k]), "step": step,
                 "x": m["x_m"], "y": m["y_m"], **shape_numbers(m["x_m"], m["y_m"], channel)}
        if fields:
            j = int(np.argmin(np.abs(field_times - wanted)))
            entry["field"] = {"t_s": float(field_times[j]), "path": fields[j][1]}
        shown.append(entry)
    for e in shown:
        e["area_ratio"] = e["area_m2"] / shown[0]["area_m2"]
    return {"channel": channel, "snapshots": shown}


def report(result):
    ch = result["channel"]
    lines = [f"Fig. 3: channel Hs = {ch.hs * 1e3:g} mm, H0 = {ch.h0 * 1e3:g} mm, "
             f"L = {ch.length * 1e3:g} mm (throat at x = {ch.length / 2 * 1e3:g} mm)",
             f"{'t wanted':>9} {'t (s)':>8} {'rear':>7} {'centroid':>9} {'front':>7} "
             f"{'front-L/2':>10} {'half h':>7} {'D':>7} {'wall gap':>9} {'A/A0':>8}   (lengths in mm)"]
    for e in result["snapshots"]:
        lines.append(
            f"{e['wanted_s']:9.4g} {e['t_s']:8.4g} {e['rear_x_m'] * 1e3:7.4f} "
            f"{e['centroid_x_m'] * 1e3:9.4f} {e['front_x_m'] * 1e3:7.4f} "
            f"{e['front_to_throat_m'] * 1e3:10.4f} {e['half_height_m'] * 1e3:7.4f} "
            f"{e['deformation']:7.4f} {e['min_wall_gap_m'] * 1e3:9.4f} {e['area_ratio']:8.5f}")
    c = [e["centroid_x_m"] for e in result["snapshots"]]
    lines.append(f"the capsule moves downstream between the snapshots: "
                 f"{all(b > a for a, b in zip(c, c[1:]))}")
    return "\n".join(lines)


def _pressure_panel(ax, field_path, mirror):
    vtu = cr.read_vtu(field_path)
    points, cells, data = vtu["points"], vtu["cells"], vtu["point_data"]
    if "p" not in data or not cells:
        return None
    tris = []
    for c in cells:  # quads (4 or 9 nodes: the corners come first in VTK order) → triangles
        a, b, cc, d = c[:4]
        tris += [(a, b, cc), (a, cc, d)]
    tris = np.array(tris)
    x, y, p = points[:, 0], points[:, 1], data["p"]
    if not np.max(p) > np.min(p):
        return None  # a uniform field (the fluid at rest at t = 0): nothing to contour
    levels = np.linspace(np.min(p), np.max(p), 30)
    art = None
    for sign in ((1, -1) if mirror else (1,)):
        art = ax.tricontourf(x * 1e3, sign * y * 1e3, tris, p, levels=levels, cmap="coolwarm")
    return art


def plot(result, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ch = result["channel"]
    n = len(result["snapshots"])
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.9 * n + 0.4), sharex=True, squeeze=False)
    xw = np.linspace(0, ch.length, 400)
    hw = ch.half_height(xw)
    for ax, e, letter in zip(axes[:, 0], result["snapshots"], "abcdefgh"):
        if "field" in e:
            art = _pressure_panel(ax, e["field"]["path"], mirror=True)
            if art is not None:
                fig.colorbar(art, ax=ax, label="p (Pa)", fraction=0.03, pad=0.01)
        ax.plot(xw * 1e3, hw * 1e3, "k-", lw=1)
        ax.plot(xw * 1e3, -hw * 1e3, "k-", lw=1)
        ax.axhline(0, color="0.6", lw=0.5, ls=":")
        x, y = np.asarray(e["x"]) * 1e3, np.asarray(e["y"]) * 1e3
        ax.plot(np.concatenate([x, x[::-1]]), np.concatenate([y, -y[::-1]]), "-", color="C3", lw=1.5)
        ax.set_aspect("equal")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{letter}) t = {e['t_s']:.3g} s", fontsize=9, loc="left")
    axes[-1, 0].set_xlabel("x (mm)")
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", help="directory written by `capsule run`")
    parser.add_argument("-o", "--output", default="docs/fig3.png", help="PNG to write")
    parser.add_argument("--times", type=float, nargs="+", default=list(PAPER_TIMES),
                        help="times to show (s); the nearest snapshot is used")
    parser.add_argument("--channel", metavar="HS,H0,L",
                        help="channel in m, if the run directory does not say")
    args = parser.parse_args(argv)
    try:
        channel = cr.Channel(*map(float, args.channel.split(","))) if args.channel else None
        result = analyse(args.run_dir, args.times, channel)
    except (cr.ResultsError, ValueError, TypeError) as e:
        print(f"fig3: {e}", file=sys.stderr)
        return 2
    print(report(result))
    plot(result, args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
