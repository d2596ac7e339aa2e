"""studies/walls.py and the wall of a run (capsule_results.Channel with a profile) on synthetic
run directories whose answers are known: Gaussian pressure peaks at known times while the
centroid moves at a known speed through a two-pore channel."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import capsule_results as cr  # noqa: E402
import walls  # noqa: E402
from test_figures import write_timeseries  # noqa: E402


def two_pores(tmp_path, peaks):
    """A run in a 9 mm channel of two cosine pores; the centroid moves at 2 mm/s from 0.75 mm;
    ``peaks`` = [(t, height)] Gaussian bumps on a 0.5 Pa base."""
    run = tmp_path / "two"
    t = np.arange(0.0, 3.8, 1e-3)
    centroid = 0.75e-3 + 2e-3 * t
    p = 0.5 + sum(h * np.exp(-((t - tp) / 0.1) ** 2) for tp, h in peaks)
    write_timeseries(run, t, p, centroid + 0.35e-3, centroid - 0.35e-3)
    channel = {"hs": 0.5e-3, "h0": 0.215e-3, "length": 9e-3,
               "profile": {"kind": "cosine", "throats": 2}}
    (run / "summary.json").write_text(json.dumps({
        "single_phase_pressure_pa": 0.5, "blocking_factor": 0.8, "startup_excluded_until_s": 0.02,
        "area_drift": {"final": 1e-4, "max_abs": 1e-4}, "mean_coupling_iterations": 2.0,
        "settings": {"channel": channel}}))
    return run


def test_the_channel_of_a_run_has_its_profile(tmp_path):
    ch = cr.channel_of_run(two_pores(tmp_path, [(1.0, 0.1)]))
    assert ch.throats == 2 and ch.period == pytest.approx(4.5e-3, rel=1e-15)
    one = cr.Channel(0.5e-3, 0.215e-3, 4.5e-3)
    x = np.linspace(0, 4.5e-3, 50)
    assert np.max(np.abs(ch.half_height(x + 4.5e-3) - one.half_height(x))) < 1e-15
    assert ch.half_height(6.75e-3) == pytest.approx(0.215e-3, rel=1e-13)


def test_one_peak_per_pore_at_its_time(tmp_path):
    # Centroid in pore 1 until t = 1.875 s: bumps at 0.6 s (0.11 Pa) and 3.0 s (0.10 Pa).
    r = walls.passages(two_pores(tmp_path, [(0.6, 0.11), (3.0, 0.10)]))
    got = [(q["pore"], round(q["t_s"], 3), round(q["extra_pa"], 6)) for q in r["passages"]]
    assert got == [(1, 0.6, 0.11), (2, 3.0, 0.1)]
    assert all(q["complete"] for q in r["passages"])


def test_a_peak_at_the_last_step_is_flagged(tmp_path):
    r = walls.passages(two_pores(tmp_path, [(0.6, 0.11), (3.9, 0.5)]))
    assert r["passages"][1]["complete"] is False
