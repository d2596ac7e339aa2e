"""The stream-function sampling of the FEniCSx fluid (``fenicsx_fluid.stream_function``): the
same definition as the Rust fluid's, checked against the vectors the Rust tests keep
(``rust-fluid/tests/data/stream_function_vectors.json``), and its adjointness."""

import json
import pathlib

import numpy as np
import pytest

from fenicsx_fluid.stream_function import (CLAMPED, EVEN, LINEAR, NATURAL, NOT_A_KNOT, ODD, WALL,
                                            QuasiSpline, StreamFunction, slope_operator)

VECTORS = (pathlib.Path(__file__).resolve().parents[2] / "rust-fluid" / "tests" / "data"
           / "stream_function_vectors.json")


def cosine_wall(hs, h0, length):
    beta, k = h0 / hs, 2 * np.pi / length
    height = lambda x: 0.5 * hs * ((1 + beta) + (1 - beta) * np.cos(k * x))  # noqa: E731
    slope = lambda x: -0.5 * hs * (1 - beta) * k * np.sin(k * x)  # noqa: E731
    return height, slope


def from_vectors(spline="interpolating"):
    v = json.loads(VECTORS.read_text())
    ch = v["channel"]
    height, slope = cosine_wall(ch["hs"], ch["h0"], ch["length"])
    nx, ny = v["nx"], v["ny"]
    sf = StreamFunction(nx, ny, ch["length"], np.reshape(v["edge_heights"], (nx + 1, ny)),
                        height, slope, spline=spline)
    return sf, v


@pytest.mark.parametrize("spline, prefix", [("interpolating", ""),
                                            ("quasi-interpolating", "quasi_")])
def test_the_rust_fluids_vectors_are_reproduced(spline, prefix):
    sf, v = from_vectors(spline)
    nx, ny = v["nx"], v["ny"]
    flux = np.reshape(v["fluxes"], (nx + 1, ny))
    u = sf.sample(flux, np.array(v["points"]))
    expected = np.array(v[prefix + "velocities"])
    assert np.abs(u - expected).max() <= 1e-12 * np.abs(expected).max()
    loads = sf.spread(np.array(v["points"]), np.array(v["forces"]))
    expected = np.reshape(v[prefix + "loads"], (nx + 1, ny))
    assert np.abs(loads - expected).max() <= 1e-12 * np.abs(expected).max()


def test_the_two_splines_differ_on_these_vectors():
    """The quasi-interpolating vectors are not the interpolating ones again (so the test above
    tells the splines apart): they differ by more than 1 % of the velocities."""
    v = json.loads(VECTORS.read_text())
    a, b = np.array(v["velocities"]), np.array(v["quasi_velocities"])
    assert np.abs(a - b).max() > 1e-2 * np.abs(a).max()


@pytest.mark.parametrize("spline", ["interpolating", "quasi-interpolating"])
def test_spreading_is_the_transpose_of_sampling(spline):
    sf, v = from_vectors(spline)
    rng = np.random.default_rng(5)
    flux = rng.standard_normal((sf.nx + 1, sf.ny))
    points, forces = np.array(v["points"]), rng.standard_normal((len(v["points"]), 2))
    power = np.sum(forces * sf.sample(flux, points))
    assert abs(power - np.sum(sf.spread(points, forces) * flux)) <= 1e-12 * abs(power)


def test_the_slope_operators_reproduce_what_their_end_conditions_allow():
    t = np.arange(9.0)
    cubic = 0.3 - 1.2 * t + 0.7 * t**2 - 0.11 * t**3
    s = slope_operator(9, NOT_A_KNOT, NOT_A_KNOT) @ cubic
    assert np.allclose(s, -1.2 + 1.4 * t - 0.33 * t**2, atol=1e-12)
    # odd at 0 and flat at 6: c1 t + c3 t³ with c1 = −108 c3
    t = np.arange(7.0)
    f = -1.08 * t + 0.01 * t**3
    s = slope_operator(7, NATURAL, CLAMPED) @ f
    assert np.allclose(s, -1.08 + 0.03 * t**2, atol=1e-12)


def test_the_quasi_interpolating_spline_keeps_its_stencils_and_its_ends():
    """``QuasiSpline`` on its own (the same construction as ``rust-fluid/src/stream/quasi.rs``):
    inside, the value stencil (−1, 4, 30, 4, −1)/36 and the slope stencil (1, −8, 0, 8, −1)/12,
    exact for cubics; an odd start keeps an odd datum's zero; a wall end keeps the data's value
    and a zero slope (no slip, the wall a streamline); linear ghosts reproduce a line to the
    ends. A wrong weight, a ghost of the wrong parity or a missing wall row fails one of them."""
    n = 12
    t = np.arange(float(n))
    lin = QuasiSpline(n, LINEAR, LINEAR)
    V, D = lin.value.toarray(), lin.slope.toarray()
    for i in range(2, n - 2):
        assert np.allclose(V[i, i - 2:i + 3], np.array([-1, 4, 30, 4, -1]) / 36, atol=1e-15)
        assert np.allclose(D[i, i - 2:i + 3], np.array([1, -8, 0, 8, -1]) / 12, atol=1e-15)
    cubic = 0.3 - 1.2 * t + 0.7 * t**2 - 0.05 * t**3
    assert np.allclose((V @ cubic)[2:-2], cubic[2:-2], atol=1e-12)
    assert np.allclose((D @ cubic)[2:-2], (-1.2 + 1.4 * t - 0.15 * t**2)[2:-2], atol=1e-12)
    line = 2.0 - 0.5 * t
    assert np.allclose(V @ line, line, atol=1e-14) and np.allclose(D @ line, -0.5, atol=1e-14)
    axis_wall = QuasiSpline(n, ODD, WALL)
    odd = t - 0.01 * t**3
    assert abs((axis_wall.value @ odd)[0]) < 1e-15
    anything = np.sin(0.9 * t) + 0.1 * t
    assert abs((axis_wall.value @ anything)[-1] - anything[-1]) < 1e-14
    assert abs((axis_wall.slope @ anything)[-1]) < 1e-14
    even_end = QuasiSpline(n, ODD, EVEN)  # zero slope only: the wall's value is not kept
    assert abs((even_end.slope @ anything)[-1]) < 1e-14
    assert abs((even_end.value @ anything)[-1] - anything[-1]) > 1e-3
    with pytest.raises(ValueError, match="3 nodes"):
        QuasiSpline(2, ODD, WALL)
