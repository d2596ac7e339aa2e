"""The FEniCSx fluid in the full channel ``−H(x) ≤ y ≤ H(x)`` (``channel.domain = "full"``):
the mesh (wall on both sides, no symmetry facets, the half mesh and its mirror) and its
checksum against Rust's; the single-phase inlet pressure equal to the half channel's to 1e-10
relative and a mirror-symmetric flow; Poiseuille exact in a straight full channel; exact point
location below the axis; the stream-function sampling equal to the half channel's on a
symmetric field; a mesh of the other domain refused."""

import numpy as np
import pytest

from fenicsx_fluid.case import Channel, Profile
from fenicsx_fluid.errors import MeshError
from fenicsx_fluid.mesh import checksum, compare_checksum, read_channel_mesh, read_checksum
from fenicsx_fluid.point_sources import locate_structured
from fenicsx_fluid.solver import FluidSolver
from fenicsx_fluid.stream_function import StreamFunction

SMALL = {"mesh": {"nx": 54, "ny": 6}}


def full(**over):
    return dict(over, channel=dict(over.get("channel", {}), domain="full"))


def test_the_full_mesh_has_both_walls_and_rusts_checksum(make_mesh):
    _, mesh_dir = make_mesh(**full(**SMALL))
    cm = read_channel_mesh(mesh_dir)
    assert (cm.nx, cm.ny, cm.rows, cm.domain, cm.axis_row) == (54, 6, 12, "full", 6)
    ours = checksum(cm)
    assert ours["facets"] == {"inlet": 12, "outlet": 12, "wall": 108, "symmetry": 0}
    assert compare_checksum(ours, read_checksum(mesh_dir)) == []
    assert cm.inlet_height == pytest.approx(1.0, rel=1e-15)  # 2Hs in mm
    # The wall facets lie on y = ±H(x), both walls alike (nx facets each).
    ch = Channel(0.5, 0.215, 4.5, Profile("cosine", 1), "full")  # mm
    f2v = cm.msh.topology.connectivity(1, 0)
    x = cm.msh.geometry.x
    v = np.array([f2v.links(f) for f in cm.facets_of("wall")]).ravel()
    p = x[v]
    assert np.abs(np.abs(p[:, 1]) - ch.height(p[:, 0])).max() < 1e-12
    assert np.sum(p[:, 1] < 0) == np.sum(p[:, 1] > 0) == 2 * 54


def test_points_below_the_axis_are_located_exactly(make_mesh):
    _, mesh_dir = make_mesh(**full(**SMALL))
    cm = read_channel_mesh(mesh_dir)
    x = np.array([[0.3, -0.2], [2.25, -0.2149], [4.4, 0.49], [1.0, 0.0]])  # mm
    cells, ref = locate_structured(cm, x)
    i = cells % cm.nx
    j = cells // cm.nx
    dx = 4.5 / 54
    assert np.array_equal(i, np.floor(x[:, 0] / dx).astype(int))
    # Row from the axis: j = ny + ⌊y·ny/Hc⌋ (Hc the chord height), below the axis for y < 0.
    hc = (1 - ref[:, 0]) * cm.column_height[i] + ref[:, 0] * cm.column_height[i + 1]
    t = x[:, 1] * cm.ny / hc + cm.ny
    assert np.array_equal(j, np.floor(t).astype(int))
    assert np.allclose(ref[:, 1], t - j, atol=1e-14)
    assert j[0] < cm.ny and j[3] == cm.ny
    with pytest.raises(Exception, match="outside"):
        locate_structured(cm, np.array([[1.0, -0.6]]))


@pytest.mark.parametrize("discretisation, inertia", [("q2-p1disc", "none"), ("q2-q1", "none"),
                                                     ("q2-p1disc", "full")])
def test_the_full_channel_gives_the_half_channels_pressure(make_mesh, resolved, discretisation,
                                                          inertia):
    fluid = {"discretisation": discretisation, "inertia": inertia}
    solvers = []
    for over in (dict(SMALL, fluid=fluid), full(**SMALL, fluid=fluid)):
        case_path, mesh_dir = make_mesh(**over)
        solvers.append(FluidSolver(resolved(case_path), mesh_dir))
    half, fullf = solvers
    assert (half.case.domain, fullf.case.domain) == ("half", "full")
    p_half, p_full = half.single_phase_pressure(), fullf.single_phase_pressure()
    print(f"{discretisation} {inertia}: half {p_half:.12e} Pa, full {p_full:.12e} Pa")
    assert abs(p_full / p_half - 1) < 1e-10
    # Mirror symmetry of the full field and agreement with the half field, sampled by the basis.
    rng = np.random.default_rng(3)
    x = rng.random(60) * 4.5
    h = np.array([fullf.case.channel.height(v * 1e-3) * 1e3 for v in x])
    up = np.column_stack([x, 0.97 * rng.random(60) * h])
    down = up * [1, -1]
    w = fullf.steady_state().x.array
    fullf.points.set_points(up)
    u_up = fullf.points.sample(w)
    fullf.points.set_points(down)
    u_down = fullf.points.sample(w)
    half.points.set_points(up)
    u_half = half.points.sample(half.steady_state().x.array)
    scale = np.abs(u_up).max()
    assert np.abs(u_up[:, 0] - u_down[:, 0]).max() < 1e-10 * scale
    assert np.abs(u_up[:, 1] + u_down[:, 1]).max() < 1e-10 * scale
    assert np.abs(u_up - u_half).max() < 1e-10 * scale


def test_poiseuille_is_exact_in_a_straight_full_channel(make_mesh, resolved):
    case_path, mesh_dir = make_mesh(**full(channel={"h0": 0.5e-3}, mesh={"nx": 30, "ny": 3},
                                           fluid={"inertia": "none"}))
    s = FluidSolver(resolved(case_path), mesh_dir)
    mu, vbar, hs, length = 1e-3, 1e-3, 0.5e-3, 4.5e-3
    assert abs(s.single_phase_pressure() / (3 * mu * vbar * length / hs**2) - 1) < 1e-10
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.random(50) * length, (2 * rng.random(50) - 1) * hs])
    s.points.set_points(x * 1e3)
    u = s.points.sample(s.steady_state().x.array) * 1e-3
    assert np.abs(u[:, 0] - 1.5 * vbar * (1 - (x[:, 1] / hs) ** 2)).max() < 1e-10 * vbar
    assert np.abs(u[:, 1]).max() < 1e-10 * vbar


def test_a_mesh_of_the_other_domain_is_refused(make_mesh, resolved):
    case_path, _ = make_mesh(**full(**SMALL))
    _, half_dir = make_mesh(**SMALL)
    with pytest.raises(MeshError, match="half channel but .* resolves channel.domain to 'full'"):
        FluidSolver(resolved(case_path), half_dir)


@pytest.mark.parametrize("spline", ["interpolating", "quasi-interpolating"])
def test_stream_function_of_a_symmetric_field_is_the_half_channels(spline):
    """ψ = q s(η̂), s odd with zero slope at η̂ = ±1 (no flux through the walls): the clamped
    spline of the full channel is odd, so it has the half channel's natural end on the axis;
    the quasi-interpolating one's odd ghost on the axis is what the symmetric data continue to
    across it, and its wall rule is the same at both walls."""
    nx, ny, length = 27, 4, 4.5
    height = lambda x: 0.5 * (1.43 + 0.57 * np.cos(2 * np.pi * x / length))
    slope = lambda x: -0.5 * 0.57 * 2 * np.pi / length * np.sin(2 * np.pi * x / length)
    k = 2 * np.pi / length
    psi = lambda x, y: (1 + 0.3 * np.sin(k * x)) * 0.0 + (
        0.5 * (3 * (y / height(x)) - (y / height(x)) ** 3)
        + 0.3 * np.sin(k * x) * (y / height(x)) * (1 - (y / height(x)) ** 2) ** 2)
    xs = np.arange(nx + 1) * length / nx

    def fluxes(rows, axis_row):
        j = np.arange(rows + 1) - axis_row
        y = j[None, :] / ny * height(xs)[:, None]
        values = psi(xs[:, None], y)
        return np.diff(values, axis=1), np.diff(y, axis=1)

    fh, eh = fluxes(ny, 0)
    ff, ef = fluxes(2 * ny, ny)
    half = StreamFunction(nx, ny, length, eh, height, slope, spline=spline)
    fullsf = StreamFunction(nx, ny, length, ef, height, slope, domain="full", spline=spline)
    rng = np.random.default_rng(5)
    x = 0.02 * length + 0.96 * length * rng.random(200)
    up = np.column_stack([x, 0.97 * rng.random(200) * height(x)])
    a, b = half.sample(fh, up), fullsf.sample(ff, up)
    c = fullsf.sample(ff, up * [1, -1])
    scale = np.abs(a).max()
    assert np.abs(a - b).max() < 1e-12 * scale
    assert np.abs(c[:, 0] - b[:, 0]).max() < 1e-12 * scale
    assert np.abs(c[:, 1] + b[:, 1]).max() < 1e-12 * scale
    # The adjoint: Σ F·U = f̄·flux in the full channel too.
    forces = rng.standard_normal((200, 2))
    assert np.isclose(np.sum(forces * b), np.sum(fullsf.spread(up, forces) * ff), rtol=1e-12)


def test_stream_function_converges_at_third_order_on_an_asymmetric_full_channel_field():
    """ψ = s(η̂) + a(x) o(η̂) + b(x) w(η̂) (η̂ = y/H; s odd with zero slope at ±1, o odd and w
    even with zero value and slope at ±1: no flux through either wall, the b-part asymmetric):
    sampled from its exact edge fluxes in the full channel, the velocity converges at third
    order, the half channel's rate (rust-fluid/tests/full_channel.rs does the same)."""
    length, beta = 4.5, 0.43
    k = 2 * np.pi / length
    height = lambda x: 0.5 * 0.5 * ((1 + beta) + (1 - beta) * np.cos(k * x))
    slope = lambda x: -0.5 * 0.5 * (1 - beta) * k * np.sin(k * x)
    a = lambda x: (0.3 * np.sin(k * x), 0.3 * k * np.cos(k * x))
    b = lambda x: (0.2 * np.cos(2 * k * x), -0.4 * k * np.sin(2 * k * x))
    s = lambda e: (0.5 * (3 * e - e**3), 1.5 * (1 - e * e))
    o = lambda e: (e * (1 - e * e) ** 2, (1 - e * e) * (1 - 5 * e * e))
    w = lambda e: ((1 - e * e) ** 2, -4 * e * (1 - e * e))

    def psi(x, y):
        e = y / height(x)
        return s(e)[0] + a(x)[0] * o(e)[0] + b(x)[0] * w(e)[0]

    def velocity(x, y):
        h, dh, e = height(x), slope(x), y / height(x)
        d_e = s(e)[1] + a(x)[0] * o(e)[1] + b(x)[0] * w(e)[1]
        return np.column_stack([d_e / h, -(a(x)[1] * o(e)[0] + b(x)[1] * w(e)[0] - d_e * e * dh / h)])

    rng = np.random.default_rng(9)
    x = (0.02 + 0.96 * rng.random(300)) * length
    pts = np.column_stack([x, (2 * rng.random(300) - 1) * 0.97 * height(x)])
    errors = []
    for nx, ny in [(27, 3), (54, 6), (108, 12), (216, 24)]:
        xs = np.arange(nx + 1) * length / nx
        y = (np.arange(2 * ny + 1) - ny)[None, :] / ny * height(xs)[:, None]
        flux = np.diff(psi(xs[:, None], y), axis=1)
        sf = StreamFunction(nx, ny, length, np.diff(y, axis=1), height, slope, domain="full")
        errors.append(np.abs(sf.sample(flux, pts) - velocity(pts[:, 0], pts[:, 1])).max())
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"full channel: errors {errors}, rates {rates}")
    # Measured 3.13, 2.80, 3.17 (the max over random points wobbles): third order.
    assert np.all(rates[1:] > 2.75) and rates[1:].mean() > 2.9, rates
