"""The membrane velocity from a C¹ stream function (``coupling.sampling = "stream-function"``),
the same definition as the Rust fluid's ``rust-fluid/src/stream.rs`` (docs/ARCHITECTURE.md,
"Membrane velocity and force spreading"); both are checked against the shared vectors
``rust-fluid/tests/data/stream_function_vectors.json``.

1. ψ at the mesh vertices: ψ = 0 at the bottom of the domain (the symmetry plane of the half
   channel, the lower wall of the full one: no flux crosses either; an asymmetric flow
   crosses the axis), and up each column ``i`` the cumulative flux ``∫ u_x dy`` through the
   vertical cell edges (the caller computes the fluxes exactly from its velocity: Gauss
   quadrature on the edge trace, :class:`EdgeFluxes`).
2. A tensor-product cubic spline ``Ψ(ξ, η)`` through them in the index coordinates
   ``ξ = x·nx/L``, ``η = y·ny/H(x) + j_a`` (``H`` the wall itself, ``j_a`` the row of the
   axis: 0 in the half channel, ``ny`` in the full one), in Hermite form: nodal slopes from the
   1-D spline systems with not-a-knot ends at the inlet and the outlet, a natural end on the
   axis of the half channel (ψ odd about it) and zero slope at a wall (no slip) — both ends of
   a column of the full channel.
   With ``spline = "quasi-interpolating"`` (``coupling.stream_spline``) the Hermite data are
   instead those of the quasi-interpolating cubic B-spline of each direction
   (:class:`QuasiSpline`, ``rust-fluid/src/stream/quasi.rs``): control points
   ``(−ψ_{i−1} + 8ψ_i − ψ_{i+1})/6``, nodal values ``(c_{i−1} + 4c_i + c_{i+1})/6`` and slopes
   ``(c_{i+1} − c_{i−1})/2``, the data continued past each end by a ghost node: linearly at
   the inlet and the outlet, oddly about the axis, and at a wall evenly with the wall's
   control point ``(3ψ_w − c_inner)/2`` (zero slope and the wall's own value: no slip and the
   wall a streamline).
3. The velocity is the curl through the map: ``u = Ψ_η·ny/H``,
   ``v = −Ψ_ξ·nx/L + Ψ_η·(η − j_a) H′/H`` — divergence-free pointwise and C¹.

Everything is linear in the fluxes (``U = S·flux``); :meth:`StreamFunction.spread` applies
``Sᵀ`` (forces → loads on the fluxes), which :class:`EdgeFluxes` turns into loads on the
velocity unknowns, so that ``Σ F·U = b·u`` (``coupling.spreading = "adjoint"``).

Layouts, ``rows`` the rows of the mesh (``ny`` or ``2ny``): fluxes ``(nx+1, rows)``,
``flux[i, k]`` through the edge of column ``i`` between vertex rows ``k`` and ``k+1`` (positive
along +x); nodal arrays ``(nx+1, rows+1)``.
"""

from __future__ import annotations

import numpy as np

NOT_A_KNOT, NATURAL, CLAMPED = "not-a-knot", "natural", "clamped"


class SlopeOperator:
    """The slopes ``s = T⁻¹R f`` of a cubic spline on ``nodes`` unit-spaced nodes (interior rows
    ``s_{k−1} + 4s_k + s_{k+1} = 3(f_{k+1} − f_{k−1})``, end rows as in
    ``rust-fluid/src/stream/spline.rs``), applied to the columns of ``f`` with a banded solve,
    and its transpose ``Rᵀ T⁻ᵀ``."""

    def __init__(self, nodes: int, start: str, end: str):
        import scipy.sparse

        if nodes < 2 or (NOT_A_KNOT in (start, end) and nodes < 4):
            raise ValueError(f"{nodes} nodes are too few for a {start}/{end} spline")
        n = nodes - 1
        T = np.zeros((nodes, nodes))
        R = np.zeros((nodes, nodes))
        for k in range(1, n):
            T[k, k - 1 : k + 2] = (1.0, 4.0, 1.0)
            R[k, k - 1], R[k, k + 1] = -3.0, 3.0
        for row, other, sign, kind in ((0, 1, 1.0, start), (n, n - 1, -1.0, end)):
            step = 1 if row == 0 else -1
            if kind == NOT_A_KNOT:
                T[row, row], T[row, other] = 1.0, 2.0
                R[row, row], R[row, row + step], R[row, row + 2 * step] = (
                    -2.5 * sign, 2.0 * sign, 0.5 * sign)
            elif kind == NATURAL:
                T[row, row], T[row, other] = 2.0, 1.0
                R[row, row], R[row, other] = -3.0 * sign, 3.0 * sign
            elif kind == CLAMPED:
                T[row, row] = 1.0
            else:
                raise ValueError(f"unknown spline end {kind!r}")
        self.dense = np.linalg.solve(T, R)
        banded = lambda M: np.stack([np.r_[0.0, np.diag(M, 1)], np.diag(M),  # noqa: E731
                                     np.r_[np.diag(M, -1), 0.0]])
        self._T, self._Tt = banded(T), banded(T.T)
        self._R = scipy.sparse.csr_matrix(R)

    def __matmul__(self, f):
        """``T⁻¹R f`` (f: (nodes,) or (nodes, m))."""
        from scipy.linalg import solve_banded

        return solve_banded((1, 1), self._T, self._R @ f)

    def transpose_apply(self, s_bar):
        """``(T⁻¹R)ᵀ s̄``."""
        from scipy.linalg import solve_banded

        return self._R.T @ solve_banded((1, 1), self._Tt, s_bar)


def slope_operator(nodes: int, start: str, end: str) -> np.ndarray:
    """The dense matrix of :class:`SlopeOperator` (for tests)."""
    return SlopeOperator(nodes, start, end).dense


#: The ghost rules of :class:`QuasiSpline` (``rust-fluid/src/stream/quasi.rs``'s ``Ghost``).
ODD, EVEN, LINEAR, WALL = "odd", "even", "linear", "wall"


class QuasiSpline:
    """The value and slope operators ``V``, ``D`` (nodes × nodes, sparse) of the
    quasi-interpolating cubic B-spline on ``nodes`` unit-spaced nodes with the ghost rules
    ``start`` and ``end`` (:data:`ODD`, :data:`EVEN`, :data:`LINEAR`, :data:`WALL`): the
    same construction as the Rust fluid's ``QuasiSpline``. Inside, ``V`` is the stencil
    ``(−1, 4, 30, 4, −1)/36`` and ``D`` ``(1, −8, 0, 8, −1)/12``."""

    def __init__(self, nodes: int, start: str, end: str):
        import scipy.sparse

        if nodes < 3:
            raise ValueError(f"a quasi-interpolating spline needs 3 nodes, got {nodes}")
        for kind in (start, end):
            if kind not in (ODD, EVEN, LINEAR, WALL):
                raise ValueError(f"unknown ghost rule {kind!r}")
        n = nodes
        # The ghost continuation: nodes −1, 0, …, n from the data.
        E = np.zeros((n + 2, n))
        E[1:n + 1] = np.eye(n)
        for row, end_node, inner, kind in ((0, 0, 1, start), (n + 1, n - 1, n - 2, end)):
            if kind == ODD:
                E[row, inner] = -1.0
            elif kind in (EVEN, WALL):
                E[row, inner] = 1.0
            else:
                E[row, end_node], E[row, inner] = 2.0, -1.0

        def stencil(w):
            return w[0] * E[:n] + w[1] * E[1:n + 1] + w[2] * E[2:]

        control = stencil((-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0))
        for kind, end_node, inner in ((start, 0, 1), (end, n - 1, n - 2)):
            if kind == WALL:  # c_w = (3 f_w − c_inner)/2: the wall's value kept
                row = -0.5 * control[inner]
                row[end_node] += 1.5
                control[end_node] = row
        value = stencil((1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0)) @ control
        slope = stencil((-0.5, 0.0, 0.5)) @ control
        self.value = scipy.sparse.csr_matrix(value)
        self.slope = scipy.sparse.csr_matrix(slope)


def hermite(t: np.ndarray):
    """The cubic Hermite basis ``[h00, h10, h01, h11]`` on [0, 1] at ``t`` (n,) and its
    derivative: two (n, 4) arrays."""
    t2, t3 = t * t, t * t * t
    h = np.stack([2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + t, -2 * t3 + 3 * t2, t3 - t2], axis=1)
    dh = np.stack([6 * t2 - 6 * t, 3 * t2 - 4 * t + 1, -6 * t2 + 6 * t, 3 * t2 - 2 * t], axis=1)
    return h, dh


class StreamFunction:
    """The stream-function sampling of the structured channel mesh: ``nx`` columns, ``ny``
    cells between the axis and the wall (``2ny`` rows in the ``"full"`` domain), ``length`` L,
    ``edge_heights`` (nx+1, rows) of the vertical edges, and the wall ``height(x)`` and
    ``slope(x)`` (vectorised, in the same length unit as the points), through the spline
    ``spline`` (``"interpolating"`` or ``"quasi-interpolating"``)."""

    def __init__(self, nx, ny, length, edge_heights, height, slope, domain="half",
                 spline="interpolating"):
        if domain not in ("half", "full"):
            raise ValueError(f"domain = {domain!r}: expected 'half' or 'full'")
        if spline not in ("interpolating", "quasi-interpolating"):
            raise ValueError(f"coupling.stream_spline = {spline!r}: expected 'interpolating' "
                             "or 'quasi-interpolating'")
        self.spline = spline
        self.nx, self.ny, self.length = int(nx), int(ny), float(length)
        self.domain = domain
        self.rows = 2 * self.ny if domain == "full" else self.ny
        self.axis_row = self.rows - self.ny
        self.edge_heights = np.asarray(edge_heights, dtype=float).reshape(self.nx + 1, self.rows)
        self.height, self.slope = height, slope
        self.along = SlopeOperator(self.nx + 1, NOT_A_KNOT, NOT_A_KNOT)
        bottom = CLAMPED if domain == "full" else NATURAL
        self.across = SlopeOperator(self.rows + 1, bottom, CLAMPED)
        self.quasi = None
        if spline == "quasi-interpolating":
            self.quasi = (QuasiSpline(self.nx + 1, LINEAR, LINEAR),
                          QuasiSpline(self.rows + 1, WALL if domain == "full" else ODD, WALL))
        self._last_stencil = None  # (points, stencil): a trial samples and spreads at the same ones

    def nodal_psi(self, flux):
        flux = np.asarray(flux, dtype=float).reshape(self.nx + 1, self.rows)
        psi = np.zeros((self.nx + 1, self.rows + 1))
        psi[:, 1:] = np.cumsum(flux, axis=1)
        return psi

    def hermite_data(self, psi):
        """(value, ψ_ξ, ψ_η, ψ_ξη) at the vertices."""
        if self.quasi is not None:
            along, across = self.quasi
            v_eta, d_eta = (across.value @ psi.T).T, (across.slope @ psi.T).T
            return (along.value @ v_eta, along.slope @ v_eta,
                    along.value @ d_eta, along.slope @ d_eta)
        d_xi = self.along @ psi
        return psi, d_xi, (self.across @ psi.T).T, (self.across @ d_xi.T).T

    def _stencil(self, points):
        """The stencil at the points, the last one again for the same points (compared
        exactly)."""
        last = self._last_stencil
        if last is not None and np.array_equal(last[0], points):
            return last[1]
        stencil = self._new_stencil(points)
        self._last_stencil = (points.copy(), stencil)
        return stencil

    def _new_stencil(self, points):
        x, y = points[:, 0], points[:, 1]
        xi = x * self.nx / self.length
        h, dh = self.height(x), self.slope(x)
        eta = y * self.ny / h + self.axis_row
        i = np.clip(np.floor(xi), 0, self.nx - 1).astype(np.int64)
        j = np.clip(np.floor(eta), 0, self.rows - 1).astype(np.int64)
        ht, dht = hermite(xi - i)
        hs, dhs = hermite(eta - j)
        corners, w_xi, w_eta = [], [], []
        for a, b in ((0, 0), (1, 0), (0, 1), (1, 1)):
            corners.append((i + a, j + b))
            vt, st, dvt, dst = ht[:, 2 * a], ht[:, 2 * a + 1], dht[:, 2 * a], dht[:, 2 * a + 1]
            vs, ss, dvs, dss = hs[:, 2 * b], hs[:, 2 * b + 1], dhs[:, 2 * b], dhs[:, 2 * b + 1]
            # data order: value, ξ-slope, η-slope, cross slope
            w_xi.append(np.stack([dvt * vs, dst * vs, dvt * ss, dst * ss], axis=1))
            w_eta.append(np.stack([vt * dvs, st * dvs, vt * dss, st * dss], axis=1))
        a_xi = np.stack([np.zeros_like(x), np.full_like(x, -self.nx / self.length)], axis=1)
        a_eta = np.stack([self.ny / h, (eta - self.axis_row) * dh / h], axis=1)
        return corners, w_xi, w_eta, a_xi, a_eta

    def sample(self, flux, points):
        """The velocities (n, 2) at ``points`` (n, 2) of the field with these edge fluxes."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        data = self.hermite_data(self.nodal_psi(flux))
        corners, w_xi, w_eta, a_xi, a_eta = self._stencil(points)
        d_xi = np.zeros(len(points))
        d_eta = np.zeros(len(points))
        for (ci, cj), wx, we in zip(corners, w_xi, w_eta):
            values = np.stack([d[ci, cj] for d in data], axis=1)
            d_xi += np.einsum("nd,nd->n", wx, values)
            d_eta += np.einsum("nd,nd->n", we, values)
        return a_xi * d_xi[:, None] + a_eta * d_eta[:, None]

    def spread(self, points, forces):
        """``Sᵀ F``: the loads (nx+1, rows) on the edge fluxes of the forces at the points."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        forces = np.asarray(forces, dtype=float).reshape(-1, 2)
        corners, w_xi, w_eta, a_xi, a_eta = self._stencil(points)
        g_xi = np.einsum("nd,nd->n", forces, a_xi)
        g_eta = np.einsum("nd,nd->n", forces, a_eta)
        size = (self.nx + 1) * (self.rows + 1)
        index = np.concatenate([ci * (self.rows + 1) + cj for ci, cj in corners])
        w = np.concatenate([g_xi[:, None] * wx + g_eta[:, None] * we
                            for wx, we in zip(w_xi, w_eta)])
        value_bar, d_xi_bar, d_eta_bar, d_xi_eta_bar = (
            np.bincount(index, weights=w[:, d], minlength=size).reshape(self.nx + 1, self.rows + 1)
            for d in range(4))
        if self.quasi is not None:
            along, across = self.quasi
            v_eta_bar = along.value.T @ value_bar + along.slope.T @ d_xi_bar
            d_eta_bar = along.value.T @ d_eta_bar + along.slope.T @ d_xi_eta_bar
            psi_bar = (across.value.T @ v_eta_bar.T + across.slope.T @ d_eta_bar.T).T
            return np.cumsum(psi_bar[:, :0:-1], axis=1)[:, ::-1]
        d_xi_total = d_xi_bar + self.across.transpose_apply(d_xi_eta_bar.T).T
        psi_bar = (value_bar + self.along.transpose_apply(d_xi_total)
                   + self.across.transpose_apply(d_eta_bar.T).T)
        # ψ[i, j] = Σ_{k<j} flux[i, k]  ⇒  flux̄[i, k] = Σ_{j>k} ψ̄[i, j]
        return np.cumsum(psi_bar[:, :0:-1], axis=1)[:, ::-1]
