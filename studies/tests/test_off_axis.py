"""studies/off_axis.py on synthetic run directories whose answers are known: a centroid moving
at 2 mm/s whose |y| decays as exp(−k x) gives d ln|y|/dx = k between every pair of stations
and |y| at each station; the full-versus-half comparison sees a known difference."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES))
import off_axis  # noqa: E402

CHANNEL = {"hs": 0.5e-3, "h0": 0.215e-3, "length": 4.5e-3, "profile": {"kind": "cosine",
                                                                       "throats": 1}}


def run_dir(tmp_path, name, y0, k, pressure_scale=1.0):
    d = tmp_path / name
    (d / "membrane").mkdir(parents=True)
    t = np.arange(0.0, 2.0, 1e-3)
    x = 0.5e-3 + 2e-3 * t
    y = y0 * np.exp(-k * (x - x[0]))
    p = pressure_scale * (0.25 + 0.05 * np.exp(-((t - 0.8) / 0.2) ** 2))
    cols = ["step", "t_s", "inlet_pressure_pa", "front_x_m", "rear_x_m", "c1_centroid_x_m",
            "c1_centroid_y_m"]
    lines = [",".join(cols)]
    for s, (ti, xi, yi, pi) in enumerate(zip(t, x, y, p)):
        lines.append(f"{s},{ti!r},{pi!r},{xi + 2e-4!r},{xi - 2e-4!r},{xi!r},{yi!r}")
    (d / "timeseries.csv").write_text("\n".join(lines) + "\n")
    (d / "summary.json").write_text(json.dumps({
        "single_phase_pressure_pa": 0.25, "peak_pressure_pa": float(p.max()),
        "peak_time_s": 0.8, "blocking_factor": 0.25 / float(p.max()),
        "mean_coupling_iterations": 2.0, "wall_time_s": 1.0, "domain": "full",
        "settings": {"channel": CHANNEL, "capsules": [{"radius": 2e-4}]}}))
    return d


def test_the_drift_rate_between_stations_is_the_decay_rate(tmp_path):
    k = 1.5e3  # 1/m: 1.5 /mm
    run = run_dir(tmp_path, "off", 0.15e-3, k)
    ch, rows = off_axis.drift(run)
    assert [r["station"] for r in rows] == list(off_axis.STATIONS)
    for r in rows:
        assert r["abs_y_m"] == pytest.approx(0.15e-3 * np.exp(-k * (r["x_m"] - 0.5e-3)),
                                             rel=1e-5)
    for r in rows[1:]:
        assert r["rate_per_m"] == pytest.approx(k, rel=1e-4)
        assert r["speed_m_per_s"] > 0


def test_the_report_gives_the_peak_ratio(tmp_path, capsys):
    off = run_dir(tmp_path, "off", 0.15e-3, 1.5e3, pressure_scale=1.02)
    on = run_dir(tmp_path, "on", 0.0, 0.0)
    off_axis.report(off, on)
    out = capsys.readouterr().out
    assert "peak off/on: 1.02000 (+2.00 %)" in out
