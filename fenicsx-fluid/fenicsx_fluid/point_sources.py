"""Point forces of the membrane on the fluid, and sampling of the fluid velocity at the same
points, with the same basis values (docs/PHYSICS.md §3, docs/ARCHITECTURE.md "Point sources").

With linear membrane segments, Eq. 18 reduces to point forces ``F_j`` (N/m) at the membrane
points ``X_j``; their virtual work on a velocity test function ``v = Σ_i v_i W_i`` is
``Σ_j F_j·v(X_j)``, so the momentum right-hand side gets

    b_i += Σ_j F_j · W_i(X_j),

and the membrane velocity is interpolated with the same values,

    U_j = u(X_j) = Σ_i u_i W_i(X_j).

Spreading and interpolation are then adjoint: ``Σ_j F_j·U_j = b·u`` exactly (the power the
membrane puts in equals the power the fluid receives), which is what keeps implicit IB
stable.

Location is exact on the structured mesh (docs/ARCHITECTURE.md "The mesh"): the column ``i``
from the vertical cell edges ``x_i``, the chord height ``Hc(x)`` of that column (the wall is a
chain of straight chords: bilinear geometry), the row ``j = ⌊y·ny/Hc⌋``. The original cell index
``c = j·nx + i`` gives the dolfinx cell on the rank owning it. The structured coordinates
``(ξ, η)`` are already the reference coordinates of the bilinear cell (its two vertical edges
make ``x`` affine in ``ξ``, and for a given ``ξ`` ``y`` is affine in ``η``), up to the order in
which dolfinx lists the cell's vertices: each owned cell keeps the symmetry of the square that
takes ``(ξ, η)`` to dolfinx's reference coordinates, found once from the geometry's input node
numbers (:class:`ReferenceMap`). No Newton iteration and no search per trial; :func:`pull_back`
(Newton on the bilinear map) is kept as the independent check of the tests. In parallel each
point is handled by the one rank owning its cell; sampled values are summed over ranks.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from .mesh import ChannelMesh


class PointOutsideError(ValueError):
    """A membrane point outside the fluid domain; names the point."""

    def __init__(self, index: int, x_mm: float, y_mm: float):
        super().__init__(
            f"membrane point {index} at ({x_mm * 1e-3:.6e}, {y_mm * 1e-3:.6e}) m lies outside"
            " the fluid domain"
        )
        self.index, self.x, self.y = index, x_mm * 1e-3, y_mm * 1e-3


def locate_structured(cm: ChannelMesh, points_mm: np.ndarray, tol: float = 1e-9):
    """Original cell index ``c = j·nx + i`` of each point (mm) and the structured reference
    coordinates ``(ξ, η) = (x·nx/L − i, y·ny/Hc(x) + j_a − j)`` (for a uniform column spacing;
    ``j_a`` the row of the axis, so ``y < 0`` lies in the lower half of the full channel).
    Points on the boundary (within ``tol`` mm) belong to the domain; any other point outside
    raises :class:`PointOutsideError`."""
    x, y = points_mm[:, 0], points_mm[:, 1]
    cx, ch = cm.column_x, cm.column_height
    i = np.clip(np.searchsorted(cx, x, side="right") - 1, 0, cm.nx - 1)
    s = (x - cx[i]) / (cx[i + 1] - cx[i])
    hc = (1 - s) * ch[i] + s * ch[i + 1]
    t = y * cm.ny / hc + cm.axis_row
    floor = -hc if cm.domain == "full" else 0.0
    bad = ((x < cx[0] - tol) | (x > cx[-1] + tol) | (y < floor - tol) | (y > hc + tol)
           | ~np.isfinite(t))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise PointOutsideError(k, x[k], y[k])
    j = np.clip(np.floor(t).astype(np.int64), 0, cm.rows - 1)
    return j * cm.nx + i, np.stack([np.clip(s, 0, 1), np.clip(t - j, 0, 1)], axis=1)


def _q1(X):
    """Bilinear basis on the reference square in basix's vertex order (0,0),(1,0),(0,1),(1,1),
    and its gradient, at points X (n,2): values (n,4), gradients (n,4,2)."""
    a, b = X[:, 0], X[:, 1]
    phi = np.stack([(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b], axis=1)
    dphi = np.stack(
        [
            np.stack([-(1 - b), -(1 - a)], axis=1),
            np.stack([1 - b, -a], axis=1),
            np.stack([-b, 1 - a], axis=1),
            np.stack([b, a], axis=1),
        ],
        axis=1,
    )
    return phi, dphi


def pull_back(cell_coords: np.ndarray, points: np.ndarray, guess=None, iterations=20):
    """Reference coordinates of ``points`` (n,2) in bilinear cells with vertex coordinates
    ``cell_coords`` (n,4,2) in dolfinx geometry order (Newton, to 1e-14 relative)."""
    X = np.full_like(points, 0.5) if guess is None else guess.copy()
    scale = np.abs(cell_coords).max(initial=0.0) + 1.0
    for _ in range(iterations):
        phi, dphi = _q1(X)
        r = np.einsum("nk,nkd->nd", phi, cell_coords) - points
        J = np.einsum("nkd,nke->nde", cell_coords, dphi)  # dx_d/dX_e
        dX = np.linalg.solve(J, r[..., None])[..., 0]
        X -= dX
        if np.abs(dX).max(initial=0.0) < 1e-15 and np.abs(r).max(initial=0.0) < 1e-14 * scale:
            break
    return X


class ReferenceMap:
    """For each owned dolfinx cell, the affine map ``X = Q (s − o)`` from the structured
    coordinates ``s = (ξ, η)`` of :func:`locate_structured` to dolfinx's reference coordinates
    ``X``: ``o`` the structured corner of dolfinx's vertex 0, the rows of ``Q`` the structured
    directions of its vertices 1 and 2 (a symmetry of the square). Built once from the geometry's
    input node numbers ``n = j·(nx+1) + i`` (docs/ARCHITECTURE.md "The mesh"); a cell whose
    vertices are not the four corners of its structured cell raises ``ValueError``."""

    def __init__(self, cm: ChannelMesh):
        msh = cm.msh
        n_owned = int(np.count_nonzero(cm.local_cell >= 0))
        original = np.empty(n_owned, dtype=np.int64)
        mine = np.flatnonzero(cm.local_cell >= 0)
        original[cm.local_cell[mine]] = mine
        ci, cj = original % cm.nx, original // cm.nx
        nodes = np.asarray(msh.geometry.input_global_indices, dtype=np.int64)
        geom = msh.geometry.dofmap.array.reshape(-1, 4)[:n_owned]
        n = nodes[geom]  # (cells, 4) input node numbers in dolfinx's vertex order
        corner = np.stack([n % (cm.nx + 1) - ci[:, None], n // (cm.nx + 1) - cj[:, None]], axis=2)
        o, e1, e2 = corner[:, 0], corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]
        square = (np.isin(corner, (0, 1)).all(axis=(1, 2))
                  & (np.abs(e1).sum(1) == 1) & (np.abs(e2).sum(1) == 1)
                  & ((e1 * e2).sum(1) == 0)
                  & (corner[:, 3] == o + e1 + e2).all(1))
        if not square.all():
            bad = int(np.flatnonzero(~square)[0])
            raise ValueError(f"{cm.path}: dolfinx cell {bad} (original {original[bad]}) has "
                             f"vertices {n[bad].tolist()}, not the corners of its structured cell")
        self.origin = o.astype(float)
        self.axes = np.stack([e1, e2], axis=1).astype(float)  # (cells, 2, 2): X = Q (s − o)

    def reference(self, cells: np.ndarray, structured: np.ndarray) -> np.ndarray:
        """dolfinx reference coordinates (n, 2) of points with structured coordinates
        ``structured`` (n, 2) in the owned local ``cells``."""
        d = structured - self.origin[cells]
        q = self.axes[cells]
        return np.stack([q[:, 0, 0] * d[:, 0] + q[:, 0, 1] * d[:, 1],
                         q[:, 1, 0] * d[:, 0] + q[:, 1, 1] * d[:, 1]], axis=1)


class PointSources:
    """Spreading ``b_i += F_j·W_i(X_j)`` and sampling ``u(X_j)`` for the velocity of a mixed
    space ``W`` (sub-space 0 a 2-vector Lagrange space). With ``pressure_gradients`` also the
    physical gradients of the pressure basis (sub-space 1, a Lagrange space) at the points and
    the cell diameters, for a stabilisation that tests the point forces with ``∇q``
    (:meth:`spread_to_pressure`)."""

    def __init__(self, cm: ChannelMesh, W, pressure_gradients: bool = False):
        self.cm, self.W = cm, W
        self._with_pressure = pressure_gradients
        if pressure_gradients:
            pe = W.sub(1).element
            if pe.needs_dof_transformations:
                raise NotImplementedError("pressure element needs DOF transformations")
            self._basix_p = pe.basix_element
            self._dofs_p = W.sub(1).dofmap.list.array.reshape(-1, pe.space_dimension)
        msh = cm.msh
        vx, vy = W.sub(0).sub(0), W.sub(0).sub(1)
        element = vx.element
        if element.needs_dof_transformations:
            raise NotImplementedError("velocity element needs DOF transformations")
        self._basix = element.basix_element
        nd = element.space_dimension
        self._dofs_x = vx.dofmap.list.array.reshape(-1, nd)
        self._dofs_y = vy.dofmap.list.array.reshape(-1, nd)
        self._geom_dofs = msh.geometry.dofmap.array.reshape(-1, 4)
        self._x = msh.geometry.x[:, :2]
        self._reference_map = ReferenceMap(cm)
        self.count = 0
        self._set_empty()

    def _set_empty(self):
        self.cells = np.empty(0, dtype=np.int64)
        self.mine = np.empty(0, dtype=np.int64)
        self.reference = np.empty((0, 2))
        self.phi = np.empty((0, self._dofs_x.shape[1]))
        if self._with_pressure:
            self.grad_psi = np.empty((0, self._dofs_p.shape[1], 2))
            self.diameter = np.empty(0)

    def set_points(self, points_mm: np.ndarray):
        """Locate the points (mm, (n,2), the same on every rank) and tabulate the basis there.
        Collective only in the sense that every rank must call it with the same points."""
        points_mm = np.asarray(points_mm, dtype=float).reshape(-1, 2)
        self.count = len(points_mm)
        if self.count == 0:
            self._set_empty()
            return
        original, structured = locate_structured(self.cm, points_mm)
        local = self.cm.local_cell[original]
        self.mine = np.flatnonzero(local >= 0)
        self.cells = local[self.mine]
        self.reference = self._reference_map.reference(self.cells, structured[self.mine])
        nd = self._dofs_x.shape[1]
        self.phi = (
            self._basix.tabulate(0, self.reference)[0, :, :, 0]
            if len(self.mine)
            else np.empty((0, nd))  # basix asserts on zero points
        )
        if self._with_pressure and len(self.mine):
            coords = self._x[self._geom_dofs[self.cells]]
            # ∇ψ = J⁻ᵀ ∇_X ψ with J = ∂x/∂X of the bilinear cell map at the point
            _, dphi = _q1(self.reference)
            J = np.einsum("nkd,nke->nde", coords, dphi)
            dpsi = self._basix_p.tabulate(1, self.reference)[1:3, :, :, 0]  # (2, n, nd)
            self.grad_psi = np.einsum("ned,enk->nkd", np.linalg.inv(J), dpsi)
            # UFL's CellDiameter: the largest distance between two vertices
            d = coords[:, :, None, :] - coords[:, None, :, :]
            self.diameter = np.sqrt((d**2).sum(-1)).max(axis=(1, 2))
        elif self._with_pressure:
            self.grad_psi = np.empty((0, self._dofs_p.shape[1], 2))
            self.diameter = np.empty(0)
        owners = self.cm.comm.allreduce(len(self.mine), op=MPI.SUM)
        if owners != self.count:
            raise RuntimeError(f"{owners} owners for {self.count} points (partition bug)")

    def spread(self, forces: np.ndarray, array: np.ndarray):
        """``array[W_i] += F_j·W_i(X_j)`` into a local (owned + ghost) array of W."""
        f = np.asarray(forces, dtype=float).reshape(-1, 2)[self.mine]
        np.add.at(array, self._dofs_x[self.cells], f[:, 0:1] * self.phi)
        np.add.at(array, self._dofs_y[self.cells], f[:, 1:2] * self.phi)

    def spread_to_pressure(self, weights: np.ndarray, forces: np.ndarray, array: np.ndarray):
        """``array[ψ_k] += w_j F_j·∇ψ_k(X_j)`` (``weights`` (n,) per point, all points)."""
        f = np.asarray(forces, dtype=float).reshape(-1, 2)[self.mine]
        w = np.asarray(weights, dtype=float)[self.mine]
        np.add.at(array, self._dofs_p[self.cells],
                  w[:, None] * np.einsum("nkd,nd->nk", self.grad_psi, f))

    def sample(self, array: np.ndarray) -> np.ndarray:
        """``u(X_j) = Σ_i u_i W_i(X_j)`` from a local array of W, summed over ranks: (n,2)."""
        out = np.zeros((self.count, 2))
        out[self.mine, 0] = np.einsum("nk,nk->n", array[self._dofs_x[self.cells]], self.phi)
        out[self.mine, 1] = np.einsum("nk,nk->n", array[self._dofs_y[self.cells]], self.phi)
        if self.cm.comm.size > 1:
            out = self.cm.comm.allreduce(out, op=MPI.SUM)
        return out


def pre_stressed_half_ring(centre_x: float, radius: float, line_tension: float, n: int):
    """A reference load (SI) for tests and checks: ``n`` points on the upper half circle of
    ``radius`` about ``(centre_x, 0)`` (both ends on the symmetry plane) carrying the Eq. 18
    forces of a uniform line tension ``T·h`` (docs/PHYSICS.md §3): ``F_j = T·h (t_j − t_{j−1})`` at
    interior points (``t_j`` the unit tangent of segment j → j+1); at the two ends the mirror
    segment's tangent is the reflection of the first/last one, so the full-ring force is
    x-only and the half ring carries half of it, ``(T·h t_x, 0)``. At rest the fluid balances
    it with the Laplace jump ``Δp = T·h / a`` (inside minus outside)."""
    theta = np.linspace(0.0, np.pi, n)
    x = np.stack([centre_x + radius * np.cos(theta), radius * np.sin(theta)], axis=1)
    x[[0, -1], 1] = 0.0
    t = np.diff(x, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    f = np.zeros_like(x)
    f[1:-1] = line_tension * (t[1:] - t[:-1])
    f[0] = [line_tension * t[0, 0], 0.0]
    f[-1] = [-line_tension * t[-1, 0], 0.0]
    return x, f
