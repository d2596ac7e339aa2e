"""Point sources and sampling (docs/PHYSICS.md §3): every point of the 238-point membrane located on the
paper mesh, the reference coordinates inverting the bilinear map, spreading and sampling
adjoint (Σ F·U = b·u), sampling exact on fields the velocity space contains, and a clear error
for a point outside the channel; plus the pre-stressed capsule at rest (Laplace jump)."""

import numpy as np
import pytest

from conftest import at_rest
from fenicsx_fluid.point_sources import (
    PointOutsideError,
    _q1,
    locate_structured,
    pre_stressed_half_ring,
)
from fenicsx_fluid.solver import FluidSolver, UNITS

A, T0H, N, CX = 0.35045e-3, 6.65e-6, 238, 0.75e-3  # docs/PHYSICS.md §2 seed capsule


def make_solver(make_mesh, resolved, discretisation="q2-p1disc", rest=False, inertia="unsteady",
                coupling=None):
    case_path, mesh_dir = make_mesh(fluid={"discretisation": discretisation, "inertia": inertia},
                                    coupling=coupling or {})
    case = resolved(case_path)
    return FluidSolver(at_rest(case) if rest else case, mesh_dir)


@pytest.fixture(scope="module")
def paper(make_mesh, resolved):
    return make_solver(make_mesh, resolved)


def test_every_membrane_point_is_located_and_pulled_back(paper):
    x, _ = pre_stressed_half_ring(CX, A, T0H, N)
    xm = x * UNITS.length
    ps = paper.points
    ps.set_points(xm)
    assert len(ps.mine) == N  # one rank: all points found here
    # push-forward of the reference coordinates reproduces the points
    coords = ps._x[ps._geom_dofs[ps.cells]]
    phi, _ = _q1(ps.reference)
    back = np.einsum("nk,nkd->nd", phi, coords)
    assert np.abs(back - xm).max() < 1e-13
    assert (ps.reference >= -1e-14).all() and (ps.reference <= 1 + 1e-14).all()
    # the structured route agrees: same cell, same coordinates up to dolfinx's axis order
    original, (xi_eta) = locate_structured(paper.cm, xm)
    assert np.array_equal(paper.cm.local_cell[original], ps.cells)
    ref = ps.reference
    assert min(np.abs(ref - xi_eta).max(), np.abs(ref[:, ::-1] - xi_eta).max()) < 1e-12


def test_point_outside_is_named(paper):
    x, _ = pre_stressed_half_ring(CX, A, T0H, N)
    x[17] = [2.25e-3, 0.22e-3]  # above the throat (H0 = 0.215 mm)
    with pytest.raises(PointOutsideError, match=r"membrane point 17 at \(2\.250000e-03, 2\.200000e-04\) m"):
        paper.points.set_points(x * UNITS.length)
    with pytest.raises(PointOutsideError, match="membrane point 3"):
        paper.points.set_points(np.array([[1e-3, 1e-4]] * 3 + [[-1e-6, 1e-4]]) * UNITS.length)


def test_sampling_is_exact_for_fields_in_the_space(paper):
    """u = (1 + 2x − 3y, 4 − x + 5y) (mm) is in mapped Q2 (bilinear geometry): the sampled values
    equal it at the membrane points — a wrong DOF layout or basis would not."""
    from dolfinx import fem

    w = fem.Function(paper.W)
    w.sub(0).interpolate(lambda x: np.stack([1 + 2 * x[0] - 3 * x[1], 4 - x[0] + 5 * x[1]]))
    x, _ = pre_stressed_half_ring(CX, A, T0H, N)
    xm = x * UNITS.length
    paper.points.set_points(xm)
    u = paper.points.sample(w.x.array)
    exact = np.stack([1 + 2 * xm[:, 0] - 3 * xm[:, 1], 4 - xm[:, 0] + 5 * xm[:, 1]], axis=1)
    assert np.abs(u - exact).max() < 1e-12


@pytest.mark.parametrize("sampling", ["basis", "stream-function"])
def test_spreading_and_sampling_are_adjoint(make_mesh, resolved, sampling):
    """Σ_j F_j·U_j = b·u to 1e-12 relative, for a solved field and random forces, with either
    sampling and its adjoint spreading; the basis spreading keeps the total force."""
    s = make_solver(make_mesh, resolved, coupling={"sampling": sampling, "spreading": "adjoint"})
    x, f = pre_stressed_half_ring(CX, A, T0H, N)
    f = f + np.random.default_rng(3).normal(scale=T0H / N, size=f.shape)
    s.initialise()
    u, _ = s.solve_step(1e-3, x, f)
    b = np.zeros_like(s.w.x.array)
    s.transfer.spread(s.points, x * UNITS.length, f, b)
    power_points = float(np.sum(f * u * UNITS.velocity))
    power_field = float(b @ s.w.x.array)
    assert abs(power_points - power_field) <= 1e-12 * abs(power_field)
    if sampling != "basis":
        return
    # partition of unity: the total spread force equals the total point force
    dofs_x = s.W.sub(0).sub(0).dofmap.list.array
    assert abs(b[np.unique(dofs_x)].sum() - f[:, 0].sum()) < 1e-12 * np.abs(f).sum()


@pytest.mark.parametrize("discretisation, sampling, spreading, rtol", [
    # measured 1.0e-5 (Q2 velocities, every transfer) and 1.0e-4 (Q1–Q1 GLS)
    ("q2-p1disc", "basis", "adjoint", 3e-5), ("q2-q1", "basis", "adjoint", 3e-5),
    ("q1-q1-gls", "basis", "adjoint", 2e-4), ("q2-p1disc", "stream-function", "basis", 3e-5),
    ("q2-p1disc", "stream-function", "adjoint", 3e-5)])
def test_pre_stressed_capsule_at_rest_has_the_laplace_jump(make_mesh, resolved, discretisation,
                                                           sampling, spreading, rtol):
    """Zero inflow, Eq. 18 forces of the uniform pre-stress on a half circle (ends x-only,
    halved): the fluid stays at rest up to spurious currents and the pressure inside exceeds the
    outside by T0·h/a (docs/PHYSICS.md §3: 0.018979 Pa in a prototype against 0.018985). With the adjoint
    stream-function spreading the pressure is the gauge-corrected one (``transfer.PressureGauge``)."""
    from dolfinx import fem

    s = make_solver(make_mesh, resolved, discretisation, rest=True,
                    coupling={"sampling": sampling, "spreading": spreading})
    s.initialise()
    x, f = pre_stressed_half_ring(CX, A, T0H, N)
    u, p_in = s.solve_step(1e-3, x, f)
    s.commit()
    laplace = T0H / A
    # mean pressure over the inner disc of radius a/2 (area-weighted), and outside at the inlet;
    # committed() adds the step's gauge to the committed pressure
    p = s.committed().sub(1)
    msh = s.cm.msh
    import ufl

    xx = ufl.SpatialCoordinate(msh)
    inside = ufl.conditional(ufl.lt((xx[0] - CX * 1e3) ** 2 + xx[1] ** 2, (0.5 * A * 1e3) ** 2), 1.0, 0.0)
    area = fem.assemble_scalar(fem.form(inside * s.dx))
    p_inside = fem.assemble_scalar(fem.form(inside * p * s.dx)) / area / UNITS.pressure
    print(f"{discretisation} {sampling}/{spreading}: inside {p_inside:.7f} Pa, Laplace {laplace:.7f}, inlet {p_in:.2e}, max|u| {np.abs(u).max():.2e}")
    assert abs(p_inside / laplace - 1) < rtol
    assert abs(p_in) < 1e-3 * laplace
    # spurious currents: tiny against the membrane's velocity scale T0h/μ = 6.65e-3 m/s
    assert np.abs(u).max() < 1e-2 * T0H / 1e-3


def test_a_trials_inlet_pressure_is_the_committed_fields_with_the_gauge_solved_once(make_mesh,
                                                                                   resolved):
    """The stream-function/adjoint pair: a trial reports the inlet pressure of ``p_S + g``
    through the gauge's functional (no solve); ``g`` is solved and added to the committed
    state when it is read (``committed()``), once. The two must agree, and the gauge must
    matter (else the test proves nothing)."""
    s = make_solver(make_mesh, resolved, "q2-p1disc", rest=False,
                    coupling={"sampling": "stream-function", "spreading": "adjoint"})
    s.initialise()
    x, f = pre_stressed_half_ring(CX, A, T0H, N)
    for _ in range(2):
        _, p_trial = s.solve_step(1e-3, x, 3.0 * f)   # a rewound trial leaves nothing behind
    s.rewind()
    u, p_trial = s.solve_step(1e-3, x, f)
    without_gauge = s.w.x.array.copy()
    s.commit()
    assert np.array_equal(s.w_n.x.array, without_gauge)  # nothing solved at commit
    p_committed = s.inlet_pressure(s.committed())
    once = s.w_n.x.array.copy()
    s.committed()
    assert np.array_equal(s.w_n.x.array, once)  # added once: a second read changes nothing
    # the gauge: the pressure of the membrane's normal load, of the order of T0·h/a
    g = np.abs(s.w_n.x.array - without_gauge).max() / UNITS.pressure
    print(f"trial {p_trial:.12e}, committed {p_committed:.12e}, max|g| {g:.3e} Pa")
    assert abs(p_trial - p_committed) < 1e-12 * abs(p_committed)
    assert g > 0.1 * T0H / A
