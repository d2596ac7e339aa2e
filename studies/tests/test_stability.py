"""The classification of study runs (studies/stability/runner.py) on synthetic summaries and
time series whose class is known, the TOML writer of study cases, and the run-length rule of the
stability study. (The runs themselves are in docs/STUDIES.md.)

    /usr/bin/python3 -m pytest studies/tests
"""

import json
import math
import sys
import tomllib
from pathlib import Path

import pytest

STUDIES = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(STUDIES / "stability"))
import runner  # noqa: E402
import stability  # noqa: E402

BASE = STUDIES.parent / "cases" / "studies" / "fig3_coarse_study.toml"

# The machine-readable side of errors as `capsule run` writes it into summary.json (the kinds
# of protocol/README.md "Error kinds"); the text of `error` is never read for the class.
L = 4.5e-3
OUTSIDE_WALL = {"error_kind": "point_outside", "error_attempts": 5,
                "error_point_m": [1.219807e-3, -1.800224e-6]}
OUTSIDE_OUTLET = {"error_kind": "point_outside", "error_attempts": 5,
                  "error_point_m": [4.501088e-3, 0.0]}
DIVERGED = {"error_kind": "diverged"}
NONFINITE = {"error_kind": "non_finite"}
RETRIES = {"error_kind": "not_converged", "error_attempts": 3}  # the last attempt's kind
VALIDATION = ("capsule: case.toml:34:1: `capsule.centre_x` = 7.5e-4: expected a capsule clear "
              "of the wall at t = 0")


def summary(complete=True, error=None, rejected=0, peak=0.35):
    """A summary; ``error`` is the machine-readable part (a dict as above) of a failed run,
    given an English text that would fool any text matching."""
    s = {"complete": complete, "error": None, "rejected_steps": rejected,
         "peak_pressure_pa": peak, "single_phase_pressure_pa": 0.25,
         "settings": {"channel": {"length": L}}}
    if error:
        s.update(error, error="not converged, non-finite, outside the fluid at (4.5e-3, 0)")
    return s


@pytest.mark.parametrize("error, kind", [
    (OUTSIDE_WALL, "point outside (wall/axis) (after 5 attempts)"),
    (OUTSIDE_OUTLET, "point outside (outlet) (after 5 attempts)"),
    (DIVERGED, "coupling diverged"),
    (NONFINITE, "non-finite"),
    (RETRIES, "not converged (after 3 attempts)"),  # named by the last, smallest-dt attempt
    ({"error_kind": "solve_failed"}, "linear solve failed"),
    ({"error_kind": "bad_mesh"}, "bad mesh"),
    ({}, "unknown (no error_kind)"),
])
def test_failure_kind_named_from_the_error_kind(error, kind):
    assert runner.failure_kind(summary(False, error) if error else summary(False)) == kind


def test_complete_runs_converged_or_recovered():
    assert runner.classify(0, summary(), "", False, None) == ("converged", "")
    assert runner.classify(0, summary(rejected=3), "", False, None) == ("recovered", "")


def test_failed_run_named():
    assert runner.classify(2, summary(False, DIVERGED), "", False, None) == \
        ("failed", "coupling diverged")


def test_validation_error_is_rejected_with_the_key():
    assert runner.classify(2, None, VALIDATION, False, None) == \
        ("rejected", "case rejected: capsule.centre_x")


def test_no_summary_without_validation_message_is_a_failure():
    cls, why = runner.classify(101, None, "thread 'main' panicked at ...", False, None)
    assert cls == "failed" and "exit 101" in why and "panicked" in why


def test_timeout_is_its_own_class():
    assert runner.classify(None, None, "", True, None)[0] == "timeout"


def test_nan_in_a_complete_run_is_a_silent_nan():
    assert runner.classify(0, summary(), "", False, ("12", "inlet_pressure_pa"))[0] == \
        "silent-nan"
    assert runner.classify(0, summary(peak=math.nan), "", False, None)[0] == "silent-nan"


def test_nan_written_before_an_unrelated_error_is_a_silent_nan():
    # A NaN in the time series that the error does not name: the NaN went unnoticed.
    cls, _ = runner.classify(2, summary(False, OUTSIDE_WALL), "", False, ("5", "area_m2"))
    assert cls == "silent-nan"
    # ... but a run that stopped *because* of the non-finite value is a named failure.
    assert runner.classify(2, summary(False, NONFINITE), "", False, ("5", "area_m2")) == \
        ("failed", "non-finite")


def test_incomplete_without_error_is_flagged():
    assert runner.classify(2, summary(False, None), "", False, None)[0] == "silent-nan"


def test_record_keeps_the_kind_for_a_later_renaming(tmp_path):
    s = summary(False, OUTSIDE_OUTLET)
    (tmp_path / "summary.json").write_text(json.dumps(s))
    rec = runner.record(tmp_path, {}, 2, "", False, 1.0)
    assert (rec["class"], rec["failure"]) == ("failed", "point outside (outlet) (after 5 attempts)")
    assert rec["error_kind"] == "point_outside" and rec["length_m"] == L
    assert rec["error_point_m"] == OUTSIDE_OUTLET["error_point_m"] and rec["error_attempts"] == 5


def test_nonfinite_in_timeseries_finds_the_first(tmp_path):
    p = tmp_path / "timeseries.csv"
    p.write_text("step,t_s,inlet_pressure_pa\n1,1e-3,0.25\n2,2e-3,NaN\n3,3e-3,inf\n")
    assert runner.nonfinite_in_timeseries(p) == ("2", "inlet_pressure_pa")
    p.write_text("step,t_s,inlet_pressure_pa\n1,1e-3,0.25\n")
    assert runner.nonfinite_in_timeseries(p) is None


def test_dump_toml_round_trips_a_case():
    base = runner.load_case(BASE)
    case = runner.make_case(base, {"time.dt": 1e-5, "coupling.scheme": "explicit",
                                   "capsule.area_correction": True, "mesh.nx": 162}, "x")
    back = tomllib.loads(runner.dump_toml(case))
    assert back == case
    assert back["time"]["dt"] == 1e-5 and back["mesh"]["nx"] == 162
    assert base["time"]["dt"] == 1e-3  # the base is not modified


def test_set_dotted_refuses_a_scalar_as_table():
    with pytest.raises(ValueError, match="name"):
        runner.set_dotted({"name": "x"}, "name.sub", 1)


def test_run_end_rule():
    base = runner.load_case(BASE)
    assert stability.run_end(base, {"time.dt": 1e-3}) == pytest.approx(0.1)
    assert stability.run_end(base, {"time.dt": 1e-2}) == pytest.approx(0.5)
    assert stability.run_end(base, {"time.dt": 1e-5}) == pytest.approx(1e-3)
    # Re = 50: V̄ = 0.05 m/s, a quarter of the transit L/V̄ = 0.09 s
    assert stability.run_end(base, {"flow.reynolds": 50.0}) == pytest.approx(0.0225)


sys.path.insert(0, str(STUDIES / "accuracy"))
import accuracy  # noqa: E402


@pytest.mark.parametrize("order", [1.0, 2.0, 3.0])
def test_gci_recovers_limit_and_order_on_non_uniform_ratios(order):
    nx = [162, 122, 243, 486]  # the mesh series' ratios, unordered on purpose
    runs = [{"overrides": {"mesh.nx": n}, "peak_pressure_pa": 0.35 + 0.04 * (81 / n) ** order}
            for n in nx]
    limit, p, unc = accuracy.gci(runs)
    assert limit == pytest.approx(0.35, rel=1e-9)
    assert p == pytest.approx(order, rel=1e-6)
    # the fine-level GCI is 1.25× its true error
    error = 0.04 * (81 / 486) ** order / (0.35 + 0.04 * (81 / 486) ** order)
    assert unc == pytest.approx(1.25 * error, rel=1e-6)


def test_gci_refuses_non_converging_data():
    def runs(q):
        return [{"overrides": {"time.dt": dt}, "peak_pressure_pa": v}
                for dt, v in zip((1e-3, 5e-4, 2.5e-4), q)]
    assert accuracy.gci(runs((0.30, 0.32, 0.31)), key="time.dt") is None  # oscillates
    assert accuracy.gci(runs((0.30, 0.30, 0.31)), key="time.dt") is None  # stalls


def write_run(run_dir, case, peak):
    run_dir.mkdir(parents=True)
    (run_dir / "case.toml").write_text(runner.dump_toml(case))
    (run_dir / "summary.json").write_text(json.dumps(dict(summary(peak=peak), steps=900,
                                                         area_drift={"final": -0.01})))
    (run_dir / "timeseries.csv").write_text("step,t_s,inlet_pressure_pa\n1,1e-3,0.3\n")


def test_adopt_files_a_sweep_run_under_the_series_run_with_its_case(tmp_path):
    base = runner.load_case(BASE)
    ov = {"mesh.nx": 243, "mesh.ny": 27, "capsule.points": 238, "time.end": accuracy.END_S,
          "capsule.area_correction": True, **accuracy.BASIS}
    good = runner.make_case(base, ov, "accuracy_243x27__area_correction=true")
    good["output"]["dir"] = "elsewhere"  # the name and the output directory may differ
    write_run(tmp_path / "sweep" / "area_correction=true", good, 0.3561)
    # The sweep states the default the mesh series leaves out: still the mesh series' run.
    plain = runner.make_case(base, {"mesh.nx": 486, "mesh.ny": 54, "capsule.points": 476,
                                    "time.end": accuracy.END_S,
                                    "capsule.area_correction": False}, "y")
    write_run(tmp_path / "sweep" / "area_correction=false", plain, 0.3548)
    wrong = runner.make_case(base, dict(ov, **{"time.dt": 5e-4}), "x")  # a key the run lacks
    write_run(tmp_path / "sweep" / "other", wrong, 0.3)
    out = tmp_path / "acc"
    status = accuracy.main(["adopt"] + [str(tmp_path / "sweep" / d) for d in (
        "area_correction=true", "area_correction=false", "other")] +
        ["--base", str(BASE), "--out", str(out)])
    assert status == 2  # the third run is no run of the study
    corrected, plain = json.loads((out / "results.json").read_text())
    assert corrected["run"] == "area_correction_mesh=243x27"
    assert corrected["series"] == "area_correction" and corrected["fluid"] == "rust"
    assert corrected["class"] == "converged" and corrected["peak_pressure_pa"] == 0.3561
    assert plain["run"] == "mesh=486x54_pts=476" and plain["series"] == "mesh"


def test_fenicsx_series_run_the_fenicsx_fluid_others_the_rust_one():
    assert {accuracy.fluid_of(s) for s in accuracy.SERIES if s.startswith("fenicsx")} == {
        "fenicsx"}
    assert accuracy.fluid_of("mesh") == accuracy.fluid_of("discretisation") == "rust"


def run_record(series, nx, peak, wall=1.0):
    ny = {81: 9, 122: 14, 162: 18, 243: 27, 486: 54}[nx]
    return {"series": series, "run": f"{series}_{nx}", "peak_pressure_pa": peak,
            "peak_time_s": 0.58, "wall_time_s": wall, "mean_coupling_iterations": 3.0,
            "overrides": {"mesh.nx": nx, "mesh.ny": ny}}


def test_space_reference_is_the_basis_series_extrapolate_with_its_gci():
    # q = 0.355 − c h for the basis series and 0.3551 + c' h for the stream function: the
    # reference comes from the basis series alone, the other is the consistency check.
    h = {162: 0.5, 243: 1 / 3, 486: 1 / 6}
    basis = [run_record("basis", nx, 0.355 - 0.003 * x) for nx, x in h.items()]
    mesh = [run_record("mesh", nx, 0.3551 + 0.002 * x) for nx, x in h.items()]
    ref, unc, lines = accuracy.space_reference(basis, mesh)
    assert ref == pytest.approx(0.355, rel=1e-9)
    fine = 0.355 - 0.003 / 6
    assert unc == pytest.approx(1.25 * (0.003 / 6) / fine, rel=1e-6)
    assert any("differ by 2.8e-04" in line for line in lines), lines
    (pair,) = [p for p in accuracy.pairs(basis, mesh) if p["overrides"]["mesh.nx"] == 486]
    assert pair["wall_time_s"] == 2.0  # the cost of both runs


def test_space_reference_without_a_converging_basis_series_is_its_finest_run():
    basis = [run_record("basis", nx, q) for nx, q in ((162, 0.350), (243, 0.353), (486, 0.352))]
    ref, unc, _ = accuracy.space_reference(basis, [])
    assert ref == 0.352 and math.isnan(unc)


def test_coupling_table_compares_each_run_with_its_imvj_twin_at_the_same_scene():
    mesh = [run_record("mesh", 81, 0.36)]
    ils = dict(run_record("coupling", 81, 0.36 * (1 + 2e-5)), run="ils_81")
    ils["overrides"] = dict(ils["overrides"], **{"coupling.scheme": "iqn-ils"})
    soft = dict(run_record("coupling", 81, 0.42), run="ca_81")
    soft["overrides"] = dict(soft["overrides"], **{"capsule.capillary_number": 0.02})
    loose = dict(run_record("coupling", 81, 0.42 * (1 - 3e-4)), run="ca_tol_81")
    loose["overrides"] = dict(soft["overrides"], **{"coupling.tolerance": 1e-2})
    rows = {line.split(" | ")[0][2:]: line for line in
            accuracy.coupling_table([ils, soft, loose], mesh)[2:] if line}
    assert "| +2.0e-05 |" in rows["ils_81"]     # against the Ca_s = 0.06 IMVJ run
    assert "| -3.0e-04 |" in rows["ca_tol_81"]  # against the Ca_s = 0.02 one, not the 0.06
    assert "| — |" in rows["ca_81"] and "| — |" in rows["mesh_81"]  # the twins themselves
