#!/usr/bin/python3
"""The off-axis capsule of docs/SCENES.md "An off-axis capsule": a capsule centred 0.3·Hs
above the axis of the seed channel (cases/scenes/off_axis.toml, the full channel, a closed
ring) against the same capsule on the axis (cases/scenes/off_axis_on_axis.toml), and the
full-versus-half verification (the on-axis case in both domains).

    /usr/bin/python3 studies/off_axis.py --off OFF --on ON [--full FULL] \\
        [-o docs/figures/off_axis.png] [--verification docs/figures/full_vs_half.png]

OFF, ON are run directories of `capsule run` for the two cases; FULL, optional, of the
on-axis case with `channel.domain = "full"`. Printed: the centroid's |y|/Hs when its x
passes a few stations before, at and after the throat (x = L/2), the mean drift speed
towards the axis between stations (µm/s) and its rate per unit length d ln|y|/dx (1/mm);
the peaks of ΔP off and on the axis; with FULL, the largest relative difference of ΔP(t)
and of the positions between the half and the full domain.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402

#: Stations of the centroid's x, in units of L (the throat at L/2).
STATIONS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)


def centroid_path(run_dir):
    """``(t, x, y)`` of the (first) capsule's centroid: the per-capsule columns of a full
    channel run, else (a half ring) x from the front and rear's mean and y = 0."""
    ts = cr.read_timeseries(run_dir)
    if "c1_centroid_y_m" in ts:
        return ts["t_s"], ts["c1_centroid_x_m"], ts["c1_centroid_y_m"]
    x = 0.5 * (ts["front_x_m"] + ts["rear_x_m"])
    return ts["t_s"], x, np.zeros_like(x)


def drift(run_dir, stations=STATIONS):
    """The centroid's |y| at the stations x = s·L it passes (linear interpolation in t), and
    the drift between successive stations."""
    ch = cr.channel_of_run(run_dir)
    t, x, y = centroid_path(run_dir)
    rows = []
    for s in stations:
        level = s * ch.length
        tc = cr.crossing_time(t, x, level)
        if tc is None:
            continue
        rows.append({"station": s, "x_m": level, "t_s": tc,
                     "abs_y_m": float(np.interp(tc, t, np.abs(y)))})
    for a, b in zip(rows, rows[1:]):
        b["speed_m_per_s"] = (a["abs_y_m"] - b["abs_y_m"]) / (b["t_s"] - a["t_s"])
        b["rate_per_m"] = (np.log(a["abs_y_m"]) - np.log(b["abs_y_m"])) / (b["x_m"] - a["x_m"])
    return ch, rows


def report(off, on, full=None):
    ch, rows = drift(off)
    print(f"centroid's |y| of {off} (Hs = {ch.hs * 1e3:g} mm, throat at x = "
          f"{ch.length / 2 * 1e3:g} mm):")
    print("  x/L   x (mm)  t (s)    |y|/Hs     drift from the previous station")
    for r in rows:
        extra = ""
        if "speed_m_per_s" in r:
            extra = (f"{r['speed_m_per_s'] * 1e6:8.2f} µm/s, d ln|y|/dx = "
                     f"{r['rate_per_m'] * 1e-3:6.3f} /mm")
        print(f"  {r['station']:.2f}  {r['x_m'] * 1e3:6.3f}  {r['t_s']:6.3f}  "
              f"{r['abs_y_m'] / ch.hs:.3e}  {extra}")
    so, sn = cr.read_summary(off), cr.read_summary(on)
    for name, s in (("off the axis", so), ("on the axis", sn)):
        print(f"{name}: peak ΔP {s['peak_pressure_pa']:.6f} Pa at t = {s['peak_time_s']:.3f} s, "
              f"single-phase {s['single_phase_pressure_pa']:.6f} Pa, f = "
              f"{s['blocking_factor']:.4f}, {s['mean_coupling_iterations']:.2f} it./step, "
              f"wall {s['wall_time_s']:.1f} s, domain {s.get('domain')}")
    single = sn["single_phase_pressure_pa"]
    po, pn = so["peak_pressure_pa"], sn["peak_pressure_pa"]
    print(f"peak off/on: {po / pn:.5f} ({(po / pn - 1) * 100:+.2f} %); extra pressure off/on: "
          f"{(po - single) / (pn - single):.4f}")
    if full is not None:
        d = full_vs_half(on, full)
        print(f"full vs half (on the axis): ΔP(t) {d['pressure']:.2e}, peak "
              f"{d['peak']:.2e} relative; positions {d['positions']:.2e} of the radius; "
              f"mirror symmetry {d['mirror']:.2e}; wall {d['wall_full']:.1f} s full, "
              f"{d['wall_half']:.1f} s half")
    return rows


def full_vs_half(half, full):
    th, tf = cr.read_timeseries(half), cr.read_timeseries(full)
    n = min(len(th["t_s"]), len(tf["t_s"]))
    ph, pf = th["inlet_pressure_pa"][1:n], tf["inlet_pressure_pa"][1:n]
    rel = np.abs(pf - ph) / np.abs(ph)
    sh, sf = cr.read_summary(half), cr.read_summary(full)
    a = sh["settings"]["capsules"][0]["radius"]
    step = min(s for s, _ in cr.membrane_snapshots(half)[-1:])
    xh = cr.read_membrane(Path(half) / "membrane" / f"membrane_{step:06d}.csv")
    xf = cr.read_membrane(Path(full) / "membrane" / f"membrane_{step:06d}.csv")
    m = len(xh["x_m"])
    upper = np.c_[xf["x_m"][:m], xf["y_m"][:m]]
    lower = np.c_[xf["x_m"][m:], xf["y_m"][m:]][::-1]
    return {
        "t": th["t_s"][1:n], "rel": rel, "pressure": float(rel.max()),
        "peak": abs(sf["peak_pressure_pa"] / sh["peak_pressure_pa"] - 1),
        "positions": float(np.abs(upper - np.c_[xh["x_m"], xh["y_m"]]).max() / a),
        "mirror": float(np.abs(lower - upper[1:-1] * [1, -1]).max() / a),
        "wall_half": sh["wall_time_s"], "wall_full": sf["wall_time_s"],
    }


def figure(off, on, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ch = cr.channel_of_run(off)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6.5), gridspec_kw={"height_ratios": [1.2, 1]})
    xs = np.linspace(0, ch.length, 400)
    h = np.array([ch.half_height(x) for x in xs])
    ax.plot(xs * 1e3, h * 1e3, "k", lw=1)
    ax.plot(xs * 1e3, -h * 1e3, "k", lw=1)
    ax.axhline(0, color="0.7", lw=0.5, ls=":")
    ts = cr.read_timeseries(off)
    snaps = cr.membrane_snapshots(off)
    chosen = [s for s in snaps if s[0] % 400 == 0]
    for step, path in chosen:
        m = cr.read_membrane(path)
        ax.plot(np.r_[m["x_m"], m["x_m"][:1]] * 1e3, np.r_[m["y_m"], m["y_m"][:1]] * 1e3,
                color="C0", lw=0.9)
        ax.annotate(f"{cr.time_of_step(ts, step):.1f} s", (m["x_m"].mean() * 1e3, 0.54),
                    ha="center", fontsize=7, color="C0")
    t, x, y = centroid_path(off)
    ax.plot(x * 1e3, y * 1e3, color="C3", lw=1, label="centroid, off the axis")
    ax.set_aspect("equal")
    ax.set_ylim(-0.55, 0.62)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title("capsule 0.3·Hs off the axis (full channel): membrane every 0.4 s", fontsize=9)
    for run, label in ((off, "off the axis (full channel)"), (on, "on the axis (half channel)")):
        s = cr.read_timeseries(run)
        keep = s["t_s"] >= 0.05
        bx.plot(s["t_s"][keep], s["inlet_pressure_pa"][keep], label=label)
    bx2 = bx.twinx()
    bx2.semilogy(t[1:], np.abs(y[1:]) / ch.hs, color="C3", lw=0.8, ls="--")
    bx2.set_ylabel("|y_c|/Hs (dashed)", color="C3")
    bx.set_xlabel("t (s)")
    bx.set_ylabel("ΔP (Pa)")
    bx.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    print(f"written {out}")


def verification_figure(half, full, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = full_vs_half(half, full)
    th, tf = cr.read_timeseries(half), cr.read_timeseries(full)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    keep = th["t_s"] >= 0.05
    ax.plot(th["t_s"][keep], th["inlet_pressure_pa"][keep], label="half channel (half ring)")
    kf = tf["t_s"] >= 0.05
    ax.plot(tf["t_s"][kf], tf["inlet_pressure_pa"][kf], "--", label="full channel (closed ring)")
    ax.set_ylabel("ΔP (Pa)")
    ax.legend(fontsize=8)
    bx.semilogy(d["t"], np.maximum(d["rel"], 1e-17), lw=0.8)
    bx.axhline(1e-8, color="C3", ls=":", lw=1, label="1e-8 (the test's bound)")
    bx.set_ylabel("|ΔP_full/ΔP_half − 1|")
    bx.set_xlabel("t (s)")
    bx.legend(fontsize=8)
    ax.set_title("the on-axis capsule in the half and the full channel", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    print(f"written {out}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--off", required=True, type=Path)
    p.add_argument("--on", required=True, type=Path)
    p.add_argument("--full", type=Path, help="the on-axis case run in the full channel")
    p.add_argument("-o", "--output", type=Path)
    p.add_argument("--verification", type=Path)
    a = p.parse_args(argv)
    try:
        report(a.off, a.on, a.full)
        if a.output:
            figure(a.off, a.on, a.output)
        if a.verification:
            if a.full is None:
                p.error("--verification needs --full")
            verification_figure(a.on, a.full, a.verification)
    except cr.ResultsError as e:
        print(f"off_axis.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
