"""studies/train_spacing.py on synthetic runs whose answers are known: the case files it
writes (the train and each capsule alone, from the base case's first [[capsule]]), the
extra pressure averaged over the second half of a run, and the smallest gap between
neighbours from the per-capsule columns.

    /usr/bin/python3 -m pytest studies/tests
"""

import sys
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES))
import train_spacing as ts  # noqa: E402


def test_the_cases_keep_the_base_tables_and_place_the_capsules():
    base = (STUDIES.parent / "cases/scenes/train.toml").read_text()
    head, lines, tail = ts.split_base(base)
    assert "[[capsule]]" not in head and tail.startswith("[time]")
    assert not any(ln.startswith("centre_x") for ln in lines)
    assert any(ln.startswith("radius_ratio = 0.6") for ln in lines)
    text = ts.case_text(head, lines, tail, "t", [0.8e-3, 1.7e-3])
    assert text.count("[[capsule]]") == 2 and 'name = "t"' in text
    assert "centre_x = 0.0008\n" in text and "centre_x = 0.0017\n" in text
    assert "[channel]" in text and "h0 = 0.5e-3" in text and "[time]" in text


def test_extra_pressure_and_gap_from_the_rows():
    rows = [{"t_s": str(t), "inlet_pressure_pa": str(1.0 + (2.0 if t >= 0.5 else 9.0)),
             "c1_front_x_m": str(1.0 + t), "c2_rear_x_m": str(1.5 + t - 0.1 * t * (1 - t))}
            for t in [0.0, 0.25, 0.5, 0.75, 1.0]]
    assert ts.extra_pressure(rows, {"single_phase_pressure_pa": 1.0}) == 2.0
    assert abs(ts.smallest_gap(rows, 2) - (0.5 - 0.1 * 0.25)) < 1e-12
    assert ts.smallest_gap(rows, 1) is None
