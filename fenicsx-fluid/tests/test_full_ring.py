"""The FEniCSx fluid with the closed membrane rings of the full channel (``channel.domain =
"full"``, or ``"auto"`` with a capsule off the axis): it takes the ring's ``2(points − 1)``
points wherever they are (below the axis included, no symmetry assumed); a ring on the axis
in the full channel moves as the half ring in the half channel (its upper nodes' velocities
and the inlet pressure to 1e-10, the lower nodes' the mirror images: the full-domain weak
form is twice the half one for a mirrored load, and the axis nodes of the closed ring carry
twice the half ring's force); an off-axis ring's step is that of the same ring mirrored
through the axis, mirrored (the full mesh is its own mirror image)."""

import subprocess

import numpy as np
from conftest import merged, write_case

from fenicsx_fluid.case import from_json
from fenicsx_fluid.fake_membrane import capsule_points

SMALL = {"nx": 54, "ny": 6}
CAPSULE = {"radius_ratio": 1.0, "capillary_number": 0.06, "points": 30, "centre_x": 0.75e-3}


def resolved_case(capsule_bin, path, channel, capsule):
    case = write_case(path, merged(mesh=SMALL, channel=channel, capsule=capsule))
    r = subprocess.run([capsule_bin, "check", str(case), "--json"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    return case, from_json(r.stdout)


def mesh_of(capsule_bin, case):
    out = case.parent / (case.stem + "_mesh")
    r = subprocess.run([capsule_bin, "mesh", str(case), "-o", str(out)], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    return out


def test_a_closed_ring_on_the_axis_moves_as_the_half_ring(capsule_bin, tmp_path):
    from fenicsx_fluid.solver import FluidSolver

    half_path, half = resolved_case(capsule_bin, tmp_path / "half.toml", {"domain": "half"},
                                    CAPSULE)
    full_path, full = resolved_case(capsule_bin, tmp_path / "full.toml", {"domain": "full"},
                                    CAPSULE)
    assert (half.domain, full.domain) == ("half", "full")
    assert (half.points, full.points) == (30, 58)
    xh, fh = capsule_points(half)
    xf, ff = capsule_points(full)
    assert xf.shape == (58, 2) and (xf[:, 1] < 0).sum() == 28
    np.testing.assert_array_equal(xf[1:29], xh[1:29])
    np.testing.assert_array_equal(xf[30:][::-1], xh[1:29] * [1.0, -1.0])
    sh, sf = FluidSolver(half, mesh_of(capsule_bin, half_path)), \
        FluidSolver(full, mesh_of(capsule_bin, full_path))
    sh.initialise()
    sf.initialise()
    dt = half.time.dt
    # Twice the pre-stress, so the membrane's load dominates the start-up from rest.
    uh, ph = sh.solve_step(dt, xh, 2 * fh)
    uf, pf = sf.solve_step(dt, xf, 2 * ff)
    scale = np.abs(uh).max()
    assert scale > 0
    assert abs(pf / ph - 1) < 1e-10, (pf, ph)
    assert np.abs(uf[:30] - uh).max() < 1e-10 * scale
    np.testing.assert_allclose(uf[30:][::-1], uh[1:29] * [1.0, -1.0], rtol=0,
                               atol=1e-10 * scale)


def test_an_off_axis_ring_is_taken_below_the_axis_and_mirrors(capsule_bin, tmp_path):
    from fenicsx_fluid.solver import FluidSolver

    below = dict(CAPSULE, centre_y=-0.1e-3)
    above = dict(CAPSULE, centre_y=0.1e-3)
    path_b, case_b = resolved_case(capsule_bin, tmp_path / "below.toml", {}, below)
    path_a, case_a = resolved_case(capsule_bin, tmp_path / "above.toml", {}, above)
    assert case_b.domain == "full" and "off the axis" in case_b.derived.domain_reason
    xb, fb = capsule_points(case_b)
    xa, fa = capsule_points(case_a)
    below_axis = (xb[:, 1] < 0).sum()
    assert xb.shape == (58, 2) and 29 < below_axis < 58, "the ring crosses the axis, mostly below"
    # Node k of the ring below is the mirror image of node −k (mod 58) of the ring above.
    mirror = (-np.arange(58)) % 58
    np.testing.assert_allclose(xa[mirror] * [1, -1], xb, rtol=0, atol=1e-18)
    mesh = mesh_of(capsule_bin, path_b)
    s = FluidSolver(case_b, mesh)
    s.initialise()
    dt = case_b.time.dt
    ub, pb = s.solve_step(dt, xb, 2 * fb)
    ua, pa = s.solve_step(dt, xa, 2 * fa)
    scale = np.abs(ub).max()
    assert np.isfinite(ub).all() and scale > 0
    # The full mesh is its own mirror image: the mirrored load gives the mirrored flow.
    assert abs(pa / pb - 1) < 1e-10, (pa, pb)
    np.testing.assert_allclose(ua[mirror] * [1.0, -1.0], ub, rtol=0, atol=1e-10 * scale)
    # Off the axis the ring's own y-velocity is not zero by symmetry.
    assert abs(ub[:, 1].mean()) > 1e-6 * scale
