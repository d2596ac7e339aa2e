"""The channel mesh written by ``capsule mesh CASE -o DIR`` as a dolfinx mesh (docs/ARCHITECTURE.md,
"The mesh").

``DIR/mesh.msh`` is gmsh MSH 2.2 ASCII in metres: quads with physical tag 10, boundary lines
tagged 1 inlet, 2 outlet, 3 wall, 4 symmetry (the half channel), or — the full channel
``−H ≤ y ≤ H`` (``channel.domain = "full"``) — 3 on both walls and no 4. It is read with meshio on rank 0, lengths are
scaled to **millimetres** (docs/PHYSICS.md §9: dolfinx's point location uses absolute tolerances), the
cells are permuted from gmsh's counter-clockwise order ``[n(i,j), n(i+1,j), n(i+1,j+1),
n(i,j+1)]`` to dolfinx's tensor order ``[n(i,j), n(i+1,j), n(i,j+1), n(i+1,j+1)]`` and the mesh
is distributed by ``dolfinx.mesh.create_mesh``. The marked lines become facet ``MeshTags`` through
``distribute_entity_data`` (vertex pairs → local facets, in parallel too), so boundary DOFs are
found topologically from those facets, never by a predicate on ``y = H(x)`` (docs/PHYSICS.md §4).

The structured layout (node ``n = j(nx+1)+i`` at ``y = (j − j_a)/ny·H(x_i)``, cell
``c = j·nx+i``, ``j_a`` the row of the axis: 0 in the half channel, ``ny`` in the full one whose
``2ny`` rows are the half mesh and its mirror image) is checked on reading and kept — with the
wall heights ``H(x_i)`` at the columns — for the exact point location of
:mod:`fenicsx_fluid.point_sources`. ``ny`` is always the number of cells between the axis and
the wall (``mesh.ny`` of the case).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI
from dolfinx import cpp as _cpp
from dolfinx import mesh as dmesh

from .errors import MeshError  # noqa: F401  (raised here, part of this module's interface)

#: Lengths inside the fluid side are millimetres: metres × MM.
MM = 1.0e3

CELL_TAG = 10
MARKERS = {"inlet": 1, "outlet": 2, "wall": 3, "symmetry": 4}

# gmsh/VTK counter-clockwise quad → dolfinx tensor-product vertex order.
_CCW_TO_TENSOR = np.array([0, 1, 3, 2])


@dataclass
class ChannelMesh:
    """The distributed dolfinx mesh (mm) with its facet markers and structure."""

    msh: dmesh.Mesh
    facets: object  # dolfinx MeshTags_int32 of the boundary facets
    nx: int
    #: Cells between the axis and the wall (``mesh.ny``).
    ny: int
    #: Rows of cells across the domain: ``ny`` (half channel) or ``2·ny`` (full).
    rows: int
    #: ``"half"`` or ``"full"``.
    domain: str
    #: Column positions ``x_i`` (mm), ``i = 0..nx``.
    column_x: np.ndarray
    #: Wall heights at the columns ``H(x_i)`` (mm): the wall is the chain of straight chords.
    column_height: np.ndarray
    #: ``local_cell[c]`` = local index of the owned dolfinx cell with original index ``c``,
    #: or −1 where this rank does not own it.
    local_cell: np.ndarray
    path: Path

    @property
    def comm(self):
        return self.msh.comm

    @property
    def axis_row(self) -> int:
        """The row of vertices on the axis ``y = 0``: 0 (half) or ``ny`` (full)."""
        return self.rows - self.ny

    @property
    def inlet_height(self) -> float:
        """Height of the inlet (mm): ``Hs`` (half) or ``2Hs`` (full)."""
        return float(self.column_height[0]) * self.rows / self.ny

    def facets_of(self, name: str) -> np.ndarray:
        """Local facet indices (owned and ghost) marked ``name``."""
        return self.facets.indices[self.facets.values == MARKERS[name]]


def _read_msh_rank0(path: Path):
    """meshio → (points mm (N,2), quads ccw (C,4), lines (F,2), line tags (F,))."""
    import meshio

    if not path.is_file():
        raise MeshError(f"{path}: no such mesh file (write it with `capsule mesh CASE -o DIR`)")
    try:
        m = meshio.read(path, file_format="gmsh")
    except Exception as e:  # meshio raises several types on malformed files
        raise MeshError(f"{path}: cannot read as gmsh MSH 2.2: {e}") from None
    if "gmsh:physical" not in m.cell_data:
        raise MeshError(f"{path}: no physical tags (`gmsh:physical`) on the elements")
    quads, lines, tags = [], [], []
    for block, phys in zip(m.cells, m.cell_data["gmsh:physical"]):
        if block.type == "quad":
            if np.any(phys != CELL_TAG):
                raise MeshError(f"{path}: quads must carry physical tag {CELL_TAG}")
            quads.append(block.data)
        elif block.type == "line":
            bad = set(np.unique(phys)) - set(MARKERS.values())
            if bad:
                raise MeshError(f"{path}: line tags {sorted(bad)}; expected 1..4")
            lines.append(block.data)
            tags.append(phys)
        else:
            raise MeshError(f"{path}: unexpected element type `{block.type}`")
    if not quads or not lines:
        raise MeshError(f"{path}: expected quads and tagged boundary lines")
    pts = np.ascontiguousarray(m.points[:, :2] * MM)
    return pts, np.vstack(quads), np.vstack(lines), np.concatenate(tags).astype(np.int32)


def _structure(path: Path, pts, quads, lines, tags):
    """Check the structured layout; return nx, ny, rows, domain, column x and wall heights
    (mm). Symmetry facets make it the half channel (``nx`` of them); without any it is the full
    channel, with ``2nx`` wall and ``2ny`` inlet facets."""
    n_sym = int(np.sum(tags == MARKERS["symmetry"]))
    n_wall = int(np.sum(tags == MARKERS["wall"]))
    rows = int(np.sum(tags == MARKERS["inlet"]))
    if n_sym > 0:
        domain, nx, ny = "half", n_sym, rows
        consistent = n_wall == nx
    else:
        domain, nx, ny = "full", n_wall // 2, rows // 2
        consistent = n_wall % 2 == 0 and rows % 2 == 0
    if (not consistent or nx < 1 or ny < 1 or len(pts) != (nx + 1) * (rows + 1)
            or len(quads) != nx * rows):
        raise MeshError(
            f"{path}: {len(pts)} nodes, {len(quads)} quads, {n_sym} symmetry, {n_wall} wall and"
            f" {rows} inlet facets do not form the structured channel mesh of"
            " docs/ARCHITECTURE.md (half: nx symmetry and nx wall facets, (nx+1)(ny+1) nodes;"
            " full: no symmetry, 2nx wall facets, (nx+1)(2ny+1) nodes)"
        )
    i, j = np.meshgrid(np.arange(nx), np.arange(rows))
    n = (j * (nx + 1) + i).ravel()
    expect = np.stack([n, n + 1, n + nx + 2, n + nx + 1], axis=1)
    if not np.array_equal(quads, expect):
        raise MeshError(f"{path}: quads are not numbered c = j·nx + i, counter-clockwise")
    column_x = pts[: nx + 1, 0].copy()
    column_height = pts[rows * (nx + 1) :, 1].copy()
    axis = pts[(rows - ny) * (nx + 1) : (rows - ny + 1) * (nx + 1), 1]
    bottom = pts[: nx + 1, 1]
    lower = -column_height if domain == "full" else np.zeros_like(column_height)
    tol = 1e-12 * float(np.max(column_height, initial=1.0))
    if (np.any(np.diff(column_x) <= 0) or np.any(column_height <= 0)
            or np.any(np.abs(axis) > tol) or np.any(np.abs(bottom - lower) > tol)):
        raise MeshError(f"{path}: node (i, j) is not at (x_i, (j − j_axis)/ny·H(x_i)) of the"
                        f" {domain} channel")
    return nx, ny, rows, domain, column_x, column_height


def read_channel_mesh(mesh_dir, comm=MPI.COMM_WORLD) -> ChannelMesh:
    """Read ``mesh_dir/mesh.msh`` on rank 0 and distribute it over ``comm`` (collective)."""
    path = Path(mesh_dir) / "mesh.msh"
    err, info = None, None
    if comm.rank == 0:
        try:
            pts, quads, lines, tags = _read_msh_rank0(path)
            info = _structure(path, pts, quads, lines, tags)
        except MeshError as e:
            err = str(e)
    err = comm.bcast(err, root=0)
    if err is not None:
        raise MeshError(err)
    nx, ny, rows, domain_kind, column_x, column_height = comm.bcast(info, root=0)
    if comm.rank != 0:
        pts = np.empty((0, 2))
        quads = np.empty((0, 4), dtype=np.int64)
        lines = np.empty((0, 2), dtype=np.int64)
        tags = np.empty((0,), dtype=np.int32)

    domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.quadrilateral, 1))
    cells = np.ascontiguousarray(quads[:, _CCW_TO_TENSOR], dtype=np.int64)
    msh = dmesh.create_mesh(comm, cells, pts, domain)
    msh.name = "channel"
    tdim = msh.topology.dim
    msh.topology.create_connectivity(tdim - 1, 0)
    msh.topology.create_connectivity(tdim - 1, tdim)
    entities, values = _cpp.io.distribute_entity_data(
        msh._mesh, tdim - 1, np.ascontiguousarray(lines, dtype=np.int64), tags
    )
    adj = _cpp.graph.AdjacencyList_int32(entities)
    facets = dmesh.meshtags_from_entities(msh, tdim - 1, adj, values.astype(np.int32))
    facets.name = "facets"

    n_owned = msh.topology.index_map(tdim).size_local
    original = np.asarray(msh.topology.original_cell_index)[:n_owned]
    local_cell = np.full(nx * rows, -1, dtype=np.int64)
    local_cell[original] = np.arange(n_owned)
    return ChannelMesh(msh, facets, nx, ny, rows, domain_kind, column_x, column_height,
                       local_cell, path)


def checksum(cm: ChannelMesh) -> dict:
    """The order-independent ``mesh_checksum.json`` quantities of docs/ARCHITECTURE.md, computed
    from the distributed dolfinx mesh (owned entities, summed over ranks; lengths in mm)."""
    msh, comm = cm.msh, cm.comm
    tdim = msh.topology.dim
    n_nodes = msh.geometry.index_map().size_local
    x = msh.geometry.x[:n_nodes, :2]
    sums = np.array(
        [
            x[:, 0].sum(),
            x[:, 1].sum(),
            (x[:, 0] ** 2).sum(),
            (x[:, 0] * x[:, 1]).sum(),
            (x[:, 1] ** 2).sum(),
        ]
    )
    sums = comm.allreduce(sums, op=MPI.SUM)
    n_owned_facets = msh.topology.index_map(tdim - 1).size_local
    counts, mids = {}, {}
    for name in MARKERS:
        f = cm.facets_of(name)
        f = f[f < n_owned_facets]
        mid = dmesh.compute_midpoints(msh, tdim - 1, f.astype(np.int32))[:, :2].sum(axis=0)
        counts[name] = int(comm.allreduce(len(f), op=MPI.SUM))
        mids[name] = [float(v) for v in comm.allreduce(mid, op=MPI.SUM)]
    return {
        "nodes": int(msh.geometry.index_map().size_global),
        "cells": int(msh.topology.index_map(tdim).size_global),
        "facets": counts,
        "sum_x": float(sums[0]),
        "sum_y": float(sums[1]),
        "sum_xx": float(sums[2]),
        "sum_xy": float(sums[3]),
        "sum_yy": float(sums[4]),
        "facet_midpoint_sum": mids,
    }


def compare_checksum(ours: dict, theirs: dict, rtol: float = 1e-12) -> list:
    """Differences between two checksums beyond ``rtol`` relative (empty when they agree)."""

    def flat(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from flat(v, f"{prefix}{k}.")
            elif isinstance(v, list):
                for i, e in enumerate(v):
                    yield f"{prefix}{k}[{i}]", float(e)
            else:
                yield f"{prefix}{k}", float(v)

    a, b = dict(flat(ours)), dict(flat(theirs))
    diffs = [f"{k}: missing" for k in sorted(set(a) ^ set(b))]
    scale = max(abs(v) for v in b.values())
    for k in sorted(set(a) & set(b)):
        if abs(a[k] - b[k]) > rtol * max(abs(b[k]), 1e-300) and abs(a[k] - b[k]) > 1e-15 * scale:
            diffs.append(f"{k}: {a[k]!r} vs {b[k]!r}")
    return diffs


def read_checksum(mesh_dir) -> dict:
    with open(Path(mesh_dir) / "mesh_checksum.json") as f:
        return json.load(f)


def main(argv=None):
    """``python -m fenicsx_fluid.mesh MESH_DIR``: compare the checksum of the distributed dolfinx
    mesh with ``MESH_DIR/mesh_checksum.json``; prints JSON, exit 1 on a mismatch, 2 on a bad
    mesh."""
    import sys

    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m fenicsx_fluid.mesh MESH_DIR", file=sys.stderr)
        return 2
    try:
        cm = read_channel_mesh(argv[0])
        ours = checksum(cm)
        diffs = compare_checksum(ours, read_checksum(argv[0]))
    except (MeshError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if cm.comm.rank == 0:
        print(json.dumps({"ranks": cm.comm.size, "differences": diffs, "checksum": ours}))
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())
