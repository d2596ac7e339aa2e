"""The wall profiles as the FEniCSx side reads them (``fenicsx_fluid.case.Channel``): a table
from ``channel.profile_file`` evaluates to SciPy's monotone cubic (``PchipInterpolator``, an
implementation independent of Rust's slopes and of this module's cubic), the cosine repeated
over N throats has period L/N, and a profile of the wrong layout is refused."""

import json

import numpy as np
import pytest
from conftest import merged, write_case

from fenicsx_fluid.case import CaseError, from_json

#: A pore throat in the layout of a measured one: irregular rows, an asymmetric constriction.
ROWS = [(0.0, 5.0e-4), (4.0e-4, 4.98e-4), (9.0e-4, 4.7e-4), (1.3e-3, 3.9e-4), (1.7e-3, 2.7e-4),
        (2.0e-3, 2.2e-4), (2.35e-3, 2.3e-4), (2.9e-3, 2.9e-4), (3.6e-3, 4.1e-4), (4.1e-3, 4.8e-4),
        (4.5e-3, 5.0e-4)]


def _wall_case(tmp_path, **channel):
    (tmp_path / "wall.csv").write_text("x, H\n" + "".join(f"{x!r}, {h!r}\n" for x, h in ROWS))
    return write_case(tmp_path / "c.toml", merged(channel=channel))


def test_a_wall_table_is_scipys_monotone_cubic(tmp_path, resolved):
    from scipy.interpolate import PchipInterpolator

    c = resolved(_wall_case(tmp_path, hs=None, h0=None, length=None,
                            profile_file="wall.csv"))
    ch = c.channel
    assert ch.profile.kind == "table" and ch.profile.file.endswith("wall.csv")
    x, h = np.array(ROWS).T
    ref = PchipInterpolator(x, h)
    s = np.linspace(0.0, 4.5e-3, 2001)
    assert np.max(np.abs(ch.height(s) - ref(s))) < 1e-15 * 5e-4
    assert np.max(np.abs(ch.slope(s) - ref.derivative()(s))) < 1e-12
    assert ch.hs == 5.0e-4 and ch.h0 == 2.2e-4 and ch.length == 4.5e-3
    # the throat is the lowest row: β = 0.44
    assert abs(c.derived.beta - 0.44) < 1e-15


def test_throats_repeat_the_cosine(tmp_path, resolved):
    c = resolved(write_case(tmp_path / "c.toml",
                            merged(channel={"length": 1.35e-2, "throats": 3})))
    ch = c.channel
    assert (ch.profile.kind, ch.profile.throats) == ("cosine", 3)
    s = np.linspace(0.0, 4.5e-3, 101)
    one = 0.5 * ch.hs * ((1 + ch.h0 / ch.hs) + (1 - ch.h0 / ch.hs) * np.cos(2 * np.pi * s / 4.5e-3))
    for k in range(3):
        assert np.max(np.abs(ch.height(s + k * 4.5e-3) - one)) < 1e-15
    assert abs(ch.height(2.25e-3 + 9e-3) - ch.h0) < 1e-18


def test_a_profile_of_another_layout_is_refused(tmp_path, resolved):
    c = resolved(_wall_case(tmp_path, hs=None, h0=None, length=None,
                            profile_file="wall.csv"))
    data = json.loads(c.text)
    bad = json.loads(c.text)
    del bad["channel"]["profile"]["slope"]
    with pytest.raises(CaseError, match=r"`channel.profile` has the keys .* for kind 'table'"):
        from_json(json.dumps(bad))
    bad = json.loads(c.text)
    bad["channel"]["profile"] = {"kind": "spline"}
    with pytest.raises(CaseError, match=r"`channel.profile.kind`"):
        from_json(json.dumps(bad))
    bad = data
    bad["channel"]["profile"]["h"] = bad["channel"]["profile"]["h"][:-1]
    with pytest.raises(CaseError, match="one length"):
        from_json(json.dumps(bad))
