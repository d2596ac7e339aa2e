"""The mesh written by ``capsule mesh`` as read into dolfinx: the checksum against the Rust
writer's, the facet markers found from the file (topologically), the structure used for
point location, and the reference-cell DPC pressure element."""


import basix
import numpy as np
import pytest
import ufl
from dolfinx import fem

from fenicsx_fluid.mesh import MARKERS, compare_checksum, checksum, read_channel_mesh, read_checksum
from fenicsx_fluid.case import Channel, Profile


@pytest.fixture(scope="module", params=[(243, 27), (81, 9)], ids=["paper", "coarse"])
def mesh(request, make_mesh):
    nx, ny = request.param
    _, d = make_mesh(mesh={"nx": nx, "ny": ny})
    return d, read_channel_mesh(d)


def test_checksum_equals_the_rust_writers(mesh):
    d, cm = mesh
    ours, theirs = checksum(cm), read_checksum(d)
    assert compare_checksum(ours, theirs, rtol=1e-12) == []
    assert ours["cells"] == cm.nx * cm.ny and ours["nodes"] == (cm.nx + 1) * (cm.ny + 1)
    assert ours["facets"] == {"inlet": cm.ny, "outlet": cm.ny, "wall": cm.nx, "symmetry": cm.nx}


def test_checksum_comparison_detects_a_difference(mesh):
    d, cm = mesh
    theirs = read_checksum(d)
    theirs["sum_xy"] *= 1 + 1e-11
    diffs = compare_checksum(checksum(cm), theirs)
    assert len(diffs) == 1 and diffs[0].startswith("sum_xy"), diffs


def test_facet_markers_lie_on_their_boundaries(mesh):
    _, cm = mesh
    msh = cm.msh
    ch = Channel(0.5, 0.215, 4.5, Profile("cosine", 1), "half")  # mm
    f2v = msh.topology.connectivity(1, 0)
    x = msh.geometry.x  # Q1 geometry: geometry nodes are the vertices, in the same order
    for name, test in {
        "inlet": lambda p: np.abs(p[:, 0]) < 1e-14,
        "outlet": lambda p: np.abs(p[:, 0] - 4.5) < 1e-12,
        "symmetry": lambda p: np.abs(p[:, 1]) < 1e-14,
        "wall": lambda p: np.abs(p[:, 1] - ch.height(p[:, 0])) < 1e-12,
    }.items():
        facets = cm.facets_of(name)
        verts = np.concatenate([f2v.links(f) for f in facets])
        assert test(x[verts]).all(), name
    assert set(np.unique(cm.facets.values)) == set(MARKERS.values())


def test_structured_cells_map_to_their_dolfinx_cells(mesh):
    """Original cell c = j·nx + i is the dolfinx cell spanning [x_i, x_{i+1}] × rows j..j+1."""
    _, cm = mesh
    msh = cm.msh
    gd = msh.geometry.dofmap.array.reshape(-1, 4)
    for c in [0, cm.nx - 1, cm.nx * cm.ny - 1, (cm.ny // 2) * cm.nx + cm.nx // 3]:
        i, j = c % cm.nx, c // cm.nx
        pts = msh.geometry.x[gd[cm.local_cell[c]], :2]
        assert np.allclose(sorted(set(np.round(pts[:, 0], 12))), cm.column_x[i : i + 2], atol=1e-12)
        ys = np.sort(pts[:, 1])
        expect = np.sort(np.concatenate([cm.column_height[i : i + 2] * j, cm.column_height[i : i + 2] * (j + 1)]) / cm.ny)
        assert np.allclose(ys, expect, atol=1e-12)


def test_dpc_pressure_is_linear_on_the_reference_cell(make_mesh):
    """basix "DPC" degree 1 spans {1, ξ, η} on the reference square (docs/PHYSICS.md §4): its basis,
    tabulated at random reference points, is reproduced exactly by a linear fit in (ξ, η)."""
    _, d = make_mesh(mesh={"nx": 81, "ny": 9})
    cm = read_channel_mesh(d)
    cell = cm.msh.ufl_cell()
    W = fem.FunctionSpace(cm.msh, ufl.MixedElement([ufl.VectorElement("Lagrange", cell, 2), ufl.FiniteElement("DPC", cell, 1)]))
    e = W.sub(1).element.basix_element
    assert e.family == basix.ElementFamily.DPC and e.degree == 1 and e.dim == 3 and e.discontinuous
    X = np.random.default_rng(1).random((20, 2))
    phi = e.tabulate(0, X)[0, :, :, 0]
    A = np.column_stack([np.ones(20), X])
    coef, *_ = np.linalg.lstsq(A, phi, rcond=None)
    assert np.abs(A @ coef - phi).max() < 1e-13
    assert np.linalg.matrix_rank(coef) == 3


def test_bad_mesh_files_name_the_file(tmp_path, make_mesh, resolved):
    from fenicsx_fluid.mesh import MeshError

    with pytest.raises(MeshError, match=r"no such mesh file .*capsule mesh"):
        read_channel_mesh(tmp_path)
    (tmp_path / "mesh.msh").write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n")
    with pytest.raises(MeshError, match=str(tmp_path / "mesh.msh")):
        read_channel_mesh(tmp_path)
    # a case whose mesh table does not match the mesh directory
    from fenicsx_fluid.solver import FluidSolver

    case, _ = make_mesh(mesh={"nx": 30, "ny": 4})
    _, other = make_mesh(mesh={"nx": 81, "ny": 9})
    with pytest.raises(MeshError, match=r"81×9 cells but .* mesh.nx = 30, mesh.ny = 4"):
        FluidSolver(resolved(case), other)
