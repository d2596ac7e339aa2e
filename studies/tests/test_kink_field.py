"""studies/accuracy/kink_field.py on series whose model is known: the three-level analysis
recovers a known order, limit and the grid convergence index's formula on the ladder's
unequal ratios, says when there is no order, and refuses a run directory that is not a
complete run, naming the file.

    /usr/bin/python3 -m pytest studies/tests
"""

import json
import sys
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES / "accuracy"))
import kink_field as kf  # noqa: E402


def test_the_triples_recover_order_limit_and_gci_of_an_exact_model():
    ny = [9, 18, 27, 36, 54]
    runs = [(n, 0.3555 - 0.02 * (1 / n) ** 2.5) for n in ny]
    out = kf.triples(runs)
    assert [levels for levels, _ in out] == [(9, 18, 27), (18, 27, 36), (27, 36, 54)]
    for (n1, n2, n3), (p, limit, gci) in out:
        assert abs(p - 2.5) < 1e-9 and abs(limit - 0.3555) < 1e-12
        v2, v3 = dict(runs)[n2], dict(runs)[n3]
        # The finest level's error is (v3 - limit)/v3; the GCI is 1.25 times its estimate.
        assert abs(gci - 1.25 * abs(v3 - limit) / v3) < 1e-9 * abs(v3 - limit) / v3 + 1e-15
        assert abs(gci - 1.25 * abs((v2 - v3) / v3) / ((n3 / n2) ** p - 1)) < 1e-15


def test_an_oscillating_series_has_no_order():
    out = kf.triples([(9, 0.354), (18, 0.356), (27, 0.355)])
    assert out == [((9, 18, 27), None)]


def test_a_run_that_did_not_finish_is_refused_by_its_file(tmp_path):
    good, bad = tmp_path / "a", tmp_path / "b"
    for d, complete in ((good, True), (bad, False)):
        d.mkdir()
        (d / "summary.json").write_text(json.dumps({
            "complete": complete, "peak_pressure_pa": 0.355,
            "settings": {"mesh": {"ny": 18 if complete else 27}}}))
    assert kf.levels([good]) == [(18, 0.355)]
    with pytest.raises(kf.LadderError, match=r"b/summary.json: complete = False"):
        kf.levels([good, bad])
    with pytest.raises(kf.LadderError, match=r"c/summary.json"):
        kf.levels([tmp_path / "c"])


def test_the_report_of_a_missing_run_exits_2_naming_it(tmp_path):
    import subprocess
    proc = subprocess.run([sys.executable, str(STUDIES / "accuracy" / "kink_field.py"), "report",
                           str(tmp_path / "missing")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "missing/summary.json" in proc.stderr and "Traceback" not in proc.stderr
