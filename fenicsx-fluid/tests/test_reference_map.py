"""The direct point location of :class:`PointSources` (structured cell + :class:`ReferenceMap`,
no search, no Newton) against dolfinx's own: the cell is one that dolfinx's bounding-box tree
reports as containing the point, and the reference coordinates are the Newton inversion of
that cell's bilinear map (:func:`pull_back`) to 1e-12 — for random points, points within
1e-12 mm of the vertical and the slanted cell edges, on the wall, on the axis and at the
corners, in the half channel (the paper mesh) and in the full one (below the axis too)."""

import numpy as np
import pytest
from dolfinx import geometry

from fenicsx_fluid.point_sources import _q1, pull_back
from fenicsx_fluid.solver import FluidSolver


def awkward_points(cm, rng, n_random=400):
    """Points (mm) everywhere a location can go wrong, all inside the domain."""
    cx, ch, ny = cm.column_x, cm.column_height, cm.ny
    lo = -1.0 if cm.domain == "full" else 0.0
    i = rng.integers(0, cm.nx, n_random)
    s = rng.random(n_random)
    hc = (1 - s) * ch[i] + s * ch[i + 1]
    pts = [np.stack([cx[i] + s * (cx[i + 1] - cx[i]), hc * rng.uniform(lo, 1.0, n_random)], 1)]
    # within 1e-12 mm of a vertical edge, either side, at a random height
    k = rng.integers(1, cm.nx, 100)
    for side in (-1e-12, 0.0, 1e-12):
        eta = rng.uniform(lo, 1.0, 100)
        pts.append(np.stack([cx[k] + side, eta * ch[k]], 1))
    # on and just below the slanted horizontal edges (rows of vertices), and on the wall
    k = rng.integers(0, cm.nx, 100)
    s = rng.random(100)
    hc = (1 - s) * ch[k] + s * ch[k + 1]
    rows = rng.integers(-ny if cm.domain == "full" else 0, ny + 1, 100)
    for rel in (0.0, -1e-13, 1e-13):
        y = np.clip(hc * rows / ny + rel, lo * hc, hc)
        pts.append(np.stack([cx[k] + s * (cx[k + 1] - cx[k]), y], 1))
    pts.append(np.stack([cx[k] + s * (cx[k + 1] - cx[k]), hc * (1 - 1e-15)], 1))  # the wall
    pts.append(np.stack([cx[k] + s * (cx[k + 1] - cx[k]), np.zeros(100)], 1))  # the axis
    corners = np.array([[cx[0], 0.0], [cx[-1], 0.0], [cx[0], ch[0]], [cx[-1], ch[-1]]])
    pts.append(corners)
    if cm.domain == "full":
        pts.append(np.array([[cx[0], -ch[0]], [cx[-1], -ch[-1]]]))
    return np.concatenate(pts)


def check_against_dolfinx(solver, rng):
    cm, ps = solver.cm, solver.points
    x = awkward_points(cm, rng)
    ps.set_points(x)
    assert len(ps.mine) == len(x)  # one rank: every point is owned here
    # dolfinx's search: the cells whose bilinear geometry contains each point
    x3 = np.c_[x, np.zeros(len(x))]
    tree = geometry.BoundingBoxTree(cm.msh, cm.msh.topology.dim)
    colliding = geometry.compute_colliding_cells(
        cm.msh, geometry.compute_collisions(tree, x3), x3)
    for k, cell in enumerate(ps.cells):
        links = colliding.links(k)
        assert len(links) >= 1, f"dolfinx finds no cell for point {k} at {x[k]}"
        assert cell in links, f"point {k} at {x[k]}: cell {cell}, dolfinx says {links}"
    # the reference coordinates: Newton on the same cells' bilinear maps
    coords = ps._x[ps._geom_dofs[ps.cells]]
    newton = pull_back(coords, x)
    assert np.abs(ps.reference - newton).max() < 1e-12
    phi, _ = _q1(ps.reference)
    assert np.abs(np.einsum("nk,nkd->nd", phi, coords) - x).max() < 1e-13
    assert ps.reference.min() >= 0.0 and ps.reference.max() <= 1.0


def test_direct_location_matches_dolfinx_on_the_paper_mesh(make_mesh, resolved):
    case_path, mesh_dir = make_mesh()
    check_against_dolfinx(FluidSolver(resolved(case_path), mesh_dir), np.random.default_rng(1))


@pytest.mark.parametrize("domain", ["half", "full"])
def test_direct_location_matches_dolfinx_on_a_small_mesh(make_mesh, resolved, domain):
    case_path, mesh_dir = make_mesh(mesh={"nx": 54, "ny": 6}, channel={"domain": domain})
    solver = FluidSolver(resolved(case_path), mesh_dir)
    assert solver.cm.domain == domain
    rng = np.random.default_rng(2)
    check_against_dolfinx(solver, rng)
    if domain == "full":  # below the axis: rows of the lower half (j < ny)
        ps, cm = solver.points, solver.cm
        ps.set_points(np.array([[1.0, -0.3], [2.25, -0.2149], [0.05, -0.49]]))
        original = np.empty(int(np.count_nonzero(cm.local_cell >= 0)), dtype=np.int64)
        mine = np.flatnonzero(cm.local_cell >= 0)
        original[cm.local_cell[mine]] = mine
        assert (original[ps.cells] // cm.nx < cm.ny).all()
