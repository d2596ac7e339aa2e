"""The records of the resolved case (``fenicsx_fluid.case``): filled from what the real binary
prints (``capsule check CASE --json``), every value taken as Rust resolved it (the inertia of
``auto`` included), read-only, and a JSON of another schema version or another layout refused
with a message naming the key; a case file the binary refuses is refused with its message."""

import dataclasses
import json

import pytest
from conftest import merged, write_case

from fenicsx_fluid import case as records
from fenicsx_fluid.case import CaseError, from_json


def _json(tmp_path, capsule_bin, tables):
    import subprocess

    path = write_case(tmp_path / "c.toml", tables)
    r = subprocess.run([capsule_bin, "check", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_records_hold_the_binary_values(tmp_path, capsule_bin, resolved):
    tables = merged(capsule={"radius_ratio": 1.63, "capillary_number": 0.06})
    data = _json(tmp_path, capsule_bin, tables)
    c = resolved(tmp_path / "c.toml")
    assert c.schema_version == records.SCHEMA_VERSION == data["schema_version"]
    assert c.name == "c" and c.mesh == records.Mesh(243, 27)
    # every number is the one Rust wrote, bit for bit (V̄ from Re, the capsule's moduli)
    assert c.flow.mean_velocity == data["flow"]["mean_velocity"]
    assert c.capsules[0].youngs_modulus == data["capsules"][0]["youngs_modulus"]
    assert c.capsules[0].pre_stress == data["capsules"][0]["pre_stress"]
    assert c.derived.lubrication_pressure_pa == data["derived"]["lubrication_pressure_pa"]
    assert c.derived.capsules[0].laplace_pressure_pa == data["derived"]["capsules"][0]["laplace_pressure_pa"]
    assert c.output.snapshots_every == data["output"]["snapshots_every"]
    assert c.text and json.loads(c.text) == data
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.fluid.density = 1.0


@pytest.mark.parametrize("end, expected", [(0.01, "unsteady"), (100.0, "none")])
def test_the_inertia_is_the_one_rust_resolved(tmp_path, resolved, end, expected):
    tables = merged(time={"end": end})
    tables["fluid"]["inertia"] = "auto"
    c = resolved(write_case(tmp_path / "c.toml", tables))
    assert c.fluid.inertia == "auto" and c.inertia == expected == c.derived.inertia


def test_the_inertia_is_taken_not_recomputed(tmp_path, capsule_bin):
    """Whatever rule Rust applies: the records carry derived.inertia, no Python rule."""
    data = _json(tmp_path, capsule_bin, merged())
    data["fluid"]["inertia"] = "auto"
    for inertia in ("none", "unsteady", "full"):
        data["derived"]["inertia"] = inertia
        assert from_json(json.dumps(data)).inertia == inertia


def test_another_schema_version_is_refused(tmp_path, capsule_bin):
    data = _json(tmp_path, capsule_bin, merged())
    current = records.SCHEMA_VERSION
    for version in (0, current - 1, current + 1, str(current), None):
        data["schema_version"] = version
        with pytest.raises(CaseError, match=rf"`schema_version` = .*schema version {current}"):
            from_json(json.dumps(data), "here")
    del data["schema_version"]
    with pytest.raises(CaseError, match="schema_version"):
        from_json(json.dumps(data))


@pytest.mark.parametrize("change, words", [
    (lambda d: d["fluid"].pop("density"), ["missing key `fluid.density`"]),
    (lambda d: d["fluid"].update(densty=1.0), ["unknown key `fluid.densty`"]),
    (lambda d: d["mesh"].update(nx=81.5), ["`mesh.nx` = 81.5", "integer"]),
    (lambda d: d["time"].update(dt="1e-3"), ["`time.dt`", "a number"]),
    (lambda d: d["derived"].pop("inertia"), ["missing key `derived.inertia`"]),
    (lambda d: d.update(channel=[1, 2]), ["`channel` is [1, 2]", "JSON object"]),
])
def test_another_layout_is_refused_naming_the_key(tmp_path, capsule_bin, change, words):
    data = _json(tmp_path, capsule_bin, merged())
    change(data)
    with pytest.raises(CaseError) as e:
        from_json(json.dumps(data), "configure: `case`")
    for w in ["configure: `case`"] + words:
        assert w in str(e.value), str(e.value)


def test_not_json_is_refused():
    with pytest.raises(CaseError, match="not JSON"):
        from_json("{nope")


def test_a_case_file_the_binary_refuses_is_a_case_error(tmp_path, resolved):
    path = write_case(tmp_path / "bad.toml", merged(fluid={"discretisaton": "q2-q1"}))
    with pytest.raises(CaseError) as e:
        resolved(path)
    assert str(path) in str(e.value) and "discretisaton" in str(e.value), str(e.value)


def test_records_carry_the_membrane_law_and_bending(tmp_path, capsule_bin, resolved):
    """Schema 2's membrane keys (the law, Skalak's C, the bending modulus, the law's moduli):
    the fluid does not use them (the forces are the membrane's) but takes them as written."""
    tables = merged(capsule={"radius_ratio": 1.63, "capillary_number": 0.06, "law": "skalak",
                             "skalak_c": 0.5, "bending_modulus": 1e-13})
    data = _json(tmp_path, capsule_bin, tables)
    c = resolved(tmp_path / "c.toml")
    assert (c.capsules[0].law, c.capsules[0].skalak_c, c.capsules[0].bending_modulus) == ("skalak", 0.5, 1e-13)
    d = c.derived.capsules[0]
    assert d.small_strain_line_stiffness_n_per_m == \
        data["derived"]["capsules"][0]["small_strain_line_stiffness_n_per_m"]
    # 2 G_s (1 + C) for Skalak
    assert abs(d.small_strain_line_stiffness_n_per_m / (3.0 * c.capsules[0].shear_modulus) - 1) < 1e-14
    assert d.tangent_line_stiffness_n_per_m > d.small_strain_line_stiffness_n_per_m


def test_records_carry_every_capsule_and_the_contact(tmp_path, capsule_bin):
    """Two ``[[capsule]]`` tables: both capsules, in order, with their derived values and the
    contact model; the fake membrane sends both rings' points, concatenated in that order."""
    from fenicsx_fluid.fake_membrane import capsule_points

    path = tmp_path / "two.toml"
    text = write_case(path, merged()).read_text()
    ring = 'radius_ratio = 1.0\ncapillary_number = 0.06\npoints = {n}\ncentre_x = {x}\n'
    text += "[[capsule]]\n" + ring.format(n=30, x=0.75e-3)
    text += "[[capsule]]\n" + ring.format(n=40, x=1.5e-3)
    path.write_text(text)
    import subprocess

    r = subprocess.run([capsule_bin, "check", str(path), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    c = from_json(r.stdout)
    assert [k.centre_x for k in c.capsules] == [0.75e-3, 1.5e-3]
    assert [k.centre_y for k in c.capsules] == [0.0, 0.0]
    assert c.points == 70
    assert len(c.derived.capsules) == 2
    gap = 1.5e-3 - 0.75e-3 - 2 * c.capsules[0].radius
    assert abs(c.derived.capsules[0].capsule_clearance_m - gap) < 1e-18
    assert c.contact.model == "harmonic"
    assert c.contact.range == min(c.derived.cell_size_m)
    x, f = capsule_points(c)
    assert x.shape == f.shape == (70, 2)
    assert abs(x[:30, 0].mean() - 0.75e-3) < 0.05e-3 and abs(x[30:, 0].mean() - 1.5e-3) < 0.05e-3
    # a malformed element is named with its index
    data = json.loads(r.stdout)
    data["capsules"][1].pop("points")
    with pytest.raises(CaseError, match=r"missing key `capsules\[1\]\.points`"):
        from_json(json.dumps(data), "here")
