"""studies/accuracy/directions.py on synthetic peaks whose model is known: the three-level
Richardson with unequal ratios recovers a known order and limit and refuses an oscillating
series, and the two-direction fit recovers the limit and both orders of an exact model.

    /usr/bin/python3 -m pytest studies/tests
"""

import sys
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES / "accuracy"))
import directions as dr  # noqa: E402


def test_richardson_with_unequal_ratios_recovers_order_and_limit():
    h = [1 / 27, 1 / 36, 1 / 54]  # ratios 1.33 and 1.5, as the ny column of the grid
    v = [0.35 + 0.8 * x ** 1.4 for x in h]
    p, limit = dr.richardson3(h, v)
    assert abs(p - 1.4) < 1e-9 and abs(limit - 0.35) < 1e-12


def test_richardson_refuses_an_oscillating_series():
    assert dr.richardson3([1 / 9, 1 / 18, 1 / 27], [0.36, 0.355, 0.357]) is None


def test_fit_recovers_an_exact_two_direction_model():
    truth = {"P": 0.3555, "a": -0.004, "p": 1.5, "b": 0.006, "q": 1.0}
    runs = [(nx, ny, truth["P"] + truth["a"] * (81 / nx) ** truth["p"]
             + truth["b"] * (9 / ny) ** truth["q"]) for nx, ny in dr.GRID]
    m = dr.fit(runs)
    assert abs(m["p"] - 1.5) < 1e-9 and abs(m["q"] - 1.0) < 1e-9
    assert abs(m["P"] - truth["P"]) < 1e-12 and m["max_residual"] < 1e-12
    assert abs(m["a"] - truth["a"]) < 1e-12 and abs(m["b"] - truth["b"]) < 1e-12


def test_points_follow_the_finer_direction():
    assert dr.points_for(81, 9) == 80
    assert dr.points_for(81, 27) == 240 and dr.points_for(243, 9) == 240
    assert dr.points_for(486, 27) == 480
