"""The case reader: defaults and derived quantities of docs/CASE_FORMAT.md, and messages that
name the file and the key of every bad value."""

import dataclasses
import math

import pytest
from conftest import merged, write_case

from fenicsx_fluid.case import CaseError, load_case


def test_defaults_and_mean_velocity_from_reynolds(tmp_path):
    tables = merged()
    del tables["channel"]
    c = load_case(write_case(tmp_path / "c.toml", tables))
    assert c.name == "c"
    assert (c.channel.hs, c.channel.h0, c.channel.length) == (0.5e-3, 0.215e-3, 4.5e-3)
    assert c.fluid.discretisation == "q2-p1disc"
    assert (c.fluid.viscous_form, c.fluid.inertia, c.fluid.time_scheme) == ("gradient", "unsteady", "bdf1")
    assert c.flow.initial == "rest" and c.fields_every == 100 and c.capsule is None
    # V̄ = Re μ / (ρ 2Hs) = 1 · 1e-3 / (1000 · 1e-3) = 1e-3 m/s (DESIGN §3)
    assert math.isclose(c.flow.mean_velocity, 1.0e-3, rel_tol=1e-15)
    assert math.isclose(float(c.channel.height(2.25e-3)), 0.215e-3, rel_tol=1e-14)
    assert math.isclose(c.channel.lubrication_pressure_drop(1e-3, 1e-3), 0.2457728, rel_tol=1e-6)


def test_reynolds_from_mean_velocity(tmp_path):
    c = load_case(write_case(tmp_path / "c.toml", merged(flow={"reynolds": None, "mean_velocity": 2e-3})))
    assert math.isclose(c.flow.reynolds, 2.0, rel_tol=1e-14)


def test_capsule_derived_quantities(tmp_path):
    cap = {"radius_ratio": 1.63, "capillary_number": 0.06}
    c = load_case(write_case(tmp_path / "c.toml", merged(capsule=cap)))
    k = c.capsule
    assert math.isclose(k.radius, 1.63 * 0.215e-3, rel_tol=1e-14)
    assert math.isclose(k.centre_x, 0.75e-3, rel_tol=1e-14)  # default L/6
    gs = 1e-3 * 1e-3 / 0.06
    assert math.isclose(k.youngs_modulus, 2 * 1.499 * gs / 1e-5, rel_tol=1e-14)
    # K = E h / (1 − ν²) = 6.65e-5 N/m and T0 h = α K (DESIGN §3, Eq. 10)
    assert math.isclose(k.youngs_modulus * k.thickness / (1 - 0.499**2), 6.65e-5, rel_tol=2e-3)
    assert math.isclose(k.pre_stress * k.thickness, 0.1 * 6.65e-5, rel_tol=2e-3)


@pytest.mark.parametrize(
    "overrides, words",
    [
        ({"fluid": {"discretisaton": "q2-q1"}}, ["fluid.discretisaton", "unknown"]),
        ({"fluid": {"discretisation": "p2-p1"}}, ["fluid.discretisation", "p2-p1", "q2-q1"]),
        ({"flow": {"mean_velocity": 1e-3}}, ["[flow]", "exactly one", "both"]),
        ({"flow": {"reynolds": -1.0}}, ["flow.reynolds", "-1.0", "> 0"]),
        ({"mesh": {"nx": 0}}, ["mesh.nx", "≥ 1"]),
        ({"mesh": {"ny": 2.5}}, ["mesh.ny", "integer"]),
        ({"channel": {"h0": 0.6e-3}}, ["channel.h0", "β"]),
        ({"channel": {"length": None}}, ["channel.length", "missing"]),
        ({"time": {"end": 1e-4}}, ["time.end", "dt"]),
        ({"": {"name": "a/b"}}, ["name"]),
        ({"coupling": {"relaxation": 1.5}}, ["coupling.relaxation", "(0, 1]"]),
        ({"capsule": {"radius": 0.3e-3, "capillary_number": 0.06, "centre_x": 0.2e-3}}, ["capsule.centre_x", "inside"]),
        ({"capsule": {"radius": 0.23e-3, "capillary_number": 0.06, "centre_x": 2.25e-3}}, ["capsule.centre_x"]),
    ],
)
def test_bad_values_name_file_and_key(tmp_path, overrides, words):
    path = write_case(tmp_path / "bad.toml", merged(**overrides))
    with pytest.raises(CaseError) as e:
        load_case(path)
    msg = str(e.value)
    assert str(path) in msg
    for w in words:
        assert w in msg, msg


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(CaseError, match="cannot read"):
        load_case(tmp_path / "nope.toml")
    p = tmp_path / "broken.toml"
    p.write_text("[mesh\nnx = 3\n")
    with pytest.raises(CaseError, match="not valid TOML"):
        load_case(p)


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"flow": {"reynolds": 2.0}}, "full"),  # Re > 1
        ({}, "unsteady"),  # t_ν = 0.25 s ≥ 1 % of end = 0.01 s
        ({"time": {"end": 100.0}}, "none"),  # t_ν < 1 % of end, no capsule
        # ... but with a capsule whose relaxation time μa/G_s is ≤ 10 t_ν: unsteady
        ({"time": {"end": 100.0}, "capsule": {"radius": 0.35e-3, "capillary_number": 0.06}}, "unsteady"),
    ],
)
def test_auto_inertia_rule(tmp_path, overrides, expected):
    tables = merged(**overrides)
    tables["fluid"]["inertia"] = "auto"
    c = load_case(write_case(tmp_path / "c.toml", tables))
    assert c.fluid.resolved_inertia == expected
    assert dataclasses.replace(c.fluid, inertia="none").resolved_inertia == "none"
