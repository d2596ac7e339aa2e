"""studies/train_throats.py on synthetic runs whose answer is known: a train whose ΔP(t) is
exactly the superposition of its capsules alone, then one 10 % off, and runs of different
lengths (a run ends when its foremost front reaches the outlet)."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import train_throats  # noqa: E402


def rows(t, p):
    return [{"t_s": repr(a), "inlet_pressure_pa": repr(b)} for a, b in zip(t, p)]


def summary(p0=0.5):
    return {"single_phase_pressure_pa": p0, "startup_excluded_until_s": 0.0}


def test_an_exact_superposition_has_no_difference_and_runs_are_cut_to_the_shortest():
    t = np.arange(0.0, 1.0, 0.01)
    one = 0.5 + 0.1 * np.exp(-((t - 0.3) / 0.1) ** 2)
    two = 0.5 + 0.2 * np.exp(-((t - 0.6) / 0.1) ** 2)
    train = 0.5 + (one - 0.5) + (two - 0.5)
    singles = [(rows(t, one), summary()), (rows(t[:80], two[:80]), summary())]
    tt, p, sup, worst, mean = train_throats.compare(rows(t, train), summary(), singles)
    assert len(tt) == 80 and worst < 1e-15 and mean < 1e-15
    np.testing.assert_allclose(sup, train[:80], rtol=1e-15)


def test_a_train_ten_percent_above_the_superposition_is_measured_so():
    t = np.arange(0.0, 1.0, 0.01)
    one = 0.5 + 0.1 * np.exp(-((t - 0.3) / 0.1) ** 2)
    singles = [(rows(t, one), summary())]
    _, _, _, worst, mean = train_throats.compare(rows(t, 1.1 * one), summary(), singles)
    assert worst == pytest.approx(0.1, rel=1e-12) and mean == pytest.approx(0.1, rel=1e-12)


def test_runs_with_other_steps_are_refused():
    t = np.arange(0.0, 1.0, 0.01)
    p = np.full_like(t, 0.5)
    with pytest.raises(ValueError, match="steps"):
        train_throats.compare(rows(t, p), summary(), [(rows(t + 0.005, p), summary())])


def test_centres_are_read_in_order():
    text = ("[[capsule]]\nradius_ratio = 1.2\ncentre_x = 0.35e-3  # m\n\n"
            "[[capsule]]\ncentre_x = 0.95e-3\n[time]\ndt = 1e-3\n")
    assert train_throats.centres(text) == [0.35e-3, 0.95e-3]
