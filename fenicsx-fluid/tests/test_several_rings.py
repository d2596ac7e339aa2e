"""Several capsules on the FEniCSx side: the fluid sees their points concatenated in the
case's order (``fake_membrane.capsule_points`` of a ``[[capsule]]`` case), and the response
to two loaded rings is the sum of the responses to each (the step is linear in the forces:
``u(F₁ + F₂) = u(F₁) + u(F₂) − u(0)``, likewise the inlet pressure), so nothing couples the
rings but the flow."""

import subprocess

import numpy as np
from conftest import merged, write_case

from fenicsx_fluid.case import from_json
from fenicsx_fluid.fake_membrane import capsule_points


def test_two_rings_respond_as_the_sum_of_each(make_mesh, capsule_bin):
    from fenicsx_fluid.solver import FluidSolver

    case_path, mesh_dir = make_mesh(mesh={"nx": 81, "ny": 9})
    text = write_case(case_path.parent / "two.toml", merged(mesh={"nx": 81, "ny": 9})).read_text()
    ring = "[[capsule]]\nradius_ratio = 1.0\ncapillary_number = 0.06\npoints = {n}\ncentre_x = {x}\n"
    (case_path.parent / "two.toml").write_text(text + ring.format(n=30, x=0.75e-3)
                                               + ring.format(n=40, x=1.5e-3))
    r = subprocess.run([capsule_bin, "check", str(case_path.parent / "two.toml"), "--json"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    case = from_json(r.stdout)
    x, f = capsule_points(case)
    assert x.shape == (70, 2)
    s = FluidSolver(case, mesh_dir)
    s.initialise()
    dt = case.time.dt
    first, second = f.copy(), f.copy()
    first[30:] = 0.0
    second[:30] = 0.0
    u_both, p_both = s.solve_step(dt, x, f)
    u_1, p_1 = s.solve_step(dt, x, first)
    u_2, p_2 = s.solve_step(dt, x, second)
    u_0, p_0 = s.solve_step(dt, x, np.zeros_like(f))
    scale = np.abs(u_both - u_0).max()
    assert scale > 0
    assert np.abs(u_both - (u_1 + u_2 - u_0)).max() < 1e-9 * scale
    # (a pre-stressed ring's own forces balance: they change the inlet pressure by 5e-10 of
    # the start-up's, so the sum holds to the round-off of the latter)
    assert abs(p_both - (p_1 + p_2 - p_0)) < 1e-13 * abs(p_0)
    # each ring's load moves its own points most
    assert np.abs(u_1 - u_0)[:30].max() > 10 * np.abs(u_1 - u_0)[30:].max()
