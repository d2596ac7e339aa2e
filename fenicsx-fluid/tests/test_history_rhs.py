"""The per-step right-hand side without the point forces, ``L(committed state) − A g``, as the
solver builds it (the history from a product with the mass matrix, the lifting kept per step
matrix: solver.py ``_assemble_rhs``) against the plain assembly of the step's linear form and
a fresh lifting, to 1e-13 relative, after several BDF2 steps with a capsule's forces — with
the unsteady and the full (semi-implicit convection) inertia and two discretisations."""

import numpy as np
import pytest
from dolfinx.fem import petsc as fem_petsc

from fenicsx_fluid.point_sources import pre_stressed_half_ring
from fenicsx_fluid.solver import UNITS, FluidSolver


@pytest.mark.parametrize("discretisation, inertia", [("q2-p1disc", "unsteady"),
                                                     ("q2-q1", "unsteady"),
                                                     ("q2-p1disc", "full")])
def test_the_cached_right_hand_side_is_the_assembled_one(make_mesh, resolved, discretisation,
                                                         inertia):
    case_path, mesh_dir = make_mesh(mesh={"nx": 81, "ny": 9},
                                    fluid={"discretisation": discretisation, "inertia": inertia,
                                           "time_scheme": "bdf2"})
    s = FluidSolver(resolved(case_path), mesh_dir)
    assert (s._history_mass is not None) == (s.comm.size == 1)
    s.initialise()
    x, f = pre_stressed_half_ring(1.0e-3, 0.35045e-3, 6.65e-6, 80)
    dt = s.case.time.dt
    for step in range(4):
        for trial in range(2):
            s.solve_step(dt * (1.0 if step < 3 else 0.5), x + [1e-6 * (step + trial), 0.0], f)
        s.commit()
        s.solve_step(dt, x, f)  # builds the base of the next step
        expected = fem_petsc.create_vector(s.L_step)
        with expected.localForm() as loc:
            loc.set(0.0)
        fem_petsc.assemble_vector(expected, s.L_step)
        fem_petsc.apply_lifting(expected, [s.a_step], bcs=[s.bcs])
        with s._b_base.localForm() as got, expected.localForm() as want:
            scale = np.abs(want.array).max()
            assert scale > 0
            assert np.abs(got.array - want.array).max() <= 1e-13 * scale, f"step {step}"
    assert UNITS.length == 1e3
