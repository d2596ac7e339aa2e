"""The two transfer operators between the membrane nodes and the fluid, as the case chooses
them (``coupling.sampling``, ``coupling.spreading``; the Rust fluid's ``rust-fluid/src/transfer.rs``
does the same; docs/ARCHITECTURE.md, "Membrane velocity and force spreading"):

- sampling ``U = S u``: the velocity basis at the nodes (:meth:`PointSources.sample`), or the
  curl of the C¹ stream function of the discrete velocity (:mod:`.stream_function`), whose
  input is the flux of ``u_x`` through every vertical cell edge;
- spreading ``b += Wᵀ F``: the velocity basis (:meth:`PointSources.spread`, Eq. 18), or the
  transpose of the sampling (``adjoint``). The pressure is then that of the load ``Sᵀ F``;
  :class:`PressureGauge` adds back what the point forces' normal load puts into it (the
  definition of ``rust-fluid/src/transfer/gauge.rs``), so every pressure reported is physical.

:class:`EdgeFluxes` computes the fluxes for any Lagrange velocity element: 3-point Gauss on
the trace of ``u_x`` along each (straight, vertical) edge, exact up to degree 5 (Q1, Q2, Q3),
with the basis of the cell to the right of the edge (the left one on the outlet); its
transpose spreads loads on the fluxes back onto the velocity unknowns.
"""

from __future__ import annotations

import numpy as np

from .point_sources import PointSources
from .stream_function import StreamFunction

_GAUSS3 = (np.array([0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6)]),
           np.array([5.0, 8.0, 5.0]) / 18.0)


class EdgeFluxes:
    """``flux[i, k] = ∫ u_x dy`` over the vertical edge of column ``i`` between vertex rows
    ``k`` and ``k+1`` (mm² · internal velocity), and its transpose: one sparse matrix ``E``
    (edges × the local velocity unknowns of the cells this rank owns), built once."""

    def __init__(self, cm, W):
        import scipy.sparse

        nx, ny = cm.nx, cm.rows  # every row of the mesh (2·mesh.ny in the full channel)
        g, w = _GAUSS3
        dy = cm.column_height / cm.ny  # (nx+1,): vertices at y = (j − j_axis)·H(x_i)/mesh.ny
        i, k, q = np.meshgrid(np.arange(nx + 1), np.arange(ny), np.arange(3), indexing="ij")
        x = cm.column_x[i]
        y = (k - cm.axis_row + g[q]) * dy[i]
        self.shape = (nx + 1, ny)
        self.edge_heights = np.broadcast_to(dy[:, None], self.shape).copy()
        weights = (w[q] * dy[i]).reshape(-1)  # per Gauss point
        edge = (i * ny + k).reshape(-1)
        points = PointSources(cm, W)
        points.set_points(np.stack([x.reshape(-1), y.reshape(-1)], axis=1))
        mine = points.mine
        dofs = points._dofs_x[points.cells]  # (owned points, dofs per cell)
        values = weights[mine, None] * points.phi
        rows = np.repeat(edge[mine], dofs.shape[1])
        n_local = W.dofmap.index_map.size_local + W.dofmap.index_map.num_ghosts
        n_local *= W.dofmap.index_map_bs
        self.matrix = scipy.sparse.csr_matrix(
            (values.reshape(-1), (rows, dofs.reshape(-1))), shape=(self.shape[0] * ny, n_local))
        self._transpose = self.matrix.T.tocsr()  # Eᵀ once (``.T`` of a CSR is rebuilt per call)
        self.comm = cm.comm

    def fluxes(self, array: np.ndarray) -> np.ndarray:
        """The fluxes (nx+1, ny) of the velocity in a local array of W (summed over ranks)."""
        flux = self.matrix @ array
        if self.comm.size > 1:
            flux = self.comm.allreduce(flux)
        return flux.reshape(self.shape)

    def spread(self, loads: np.ndarray, array: np.ndarray):
        """``array += Eᵀ loads`` into a local (owned + ghost) array of W."""
        array += self.transpose_apply(loads)

    def transpose_apply(self, loads: np.ndarray) -> np.ndarray:
        """``Eᵀ loads``: a new local (owned + ghost) array of W."""
        return self._transpose @ np.asarray(loads, dtype=float).reshape(-1)


class Transfer:
    """Sampling and spreading of one solver; ``channel_mm`` gives the wall ``height(x)`` and
    ``slope(x)`` with lengths in mm; ``stream_spline`` the stream function's spline."""

    def __init__(self, sampling: str, spreading: str, cm, W, height_mm, slope,
                 stream_spline: str = "interpolating"):
        if sampling not in ("basis", "stream-function"):
            raise ValueError(f"coupling.sampling = {sampling!r}: expected basis or stream-function")
        if spreading not in ("adjoint", "basis"):
            raise ValueError(f"coupling.spreading = {spreading!r}: expected adjoint or basis")
        self.sampling, self.spreading = sampling, spreading
        self.edges = self.stream = None
        self._last_load = None  # (x_mm, forces, Eᵀ Sᵀ F) of the last stream_load
        if sampling == "stream-function":
            self.edges = EdgeFluxes(cm, W)
            self.stream = StreamFunction(cm.nx, cm.ny, cm.column_x[-1], self.edges.edge_heights,
                                         height_mm, slope, domain=cm.domain,
                                         spline=stream_spline)

    @property
    def adjoint_stream_function(self) -> bool:
        """The spreading is the stream function's transpose (its pressure needs the gauge)."""
        return self.stream is not None and self.spreading == "adjoint"

    def spread(self, points: PointSources, x_mm, forces, array):
        """``array += Wᵀ F`` for the forces at the points (located in ``points``)."""
        if self.stream is not None and self.spreading == "adjoint":
            array += self.stream_load(x_mm, forces)
        else:
            points.spread(forces, array)

    def stream_load(self, x_mm, forces) -> np.ndarray:
        """``Eᵀ Sᵀ F`` (a local array of W, not to be modified) of the forces at the points.
        A trial needs it twice, for its right-hand side and for the pressure gauge's load:
        the last one is kept and returned again for the same points and forces (compared
        exactly)."""
        x_mm = np.asarray(x_mm, dtype=float)
        forces = np.asarray(forces, dtype=float)
        last = self._last_load
        if (last is not None and np.array_equal(last[0], x_mm)
                and np.array_equal(last[1], forces)):
            return last[2]
        load = self.edges.transpose_apply(self.stream.spread(x_mm, forces))
        self._last_load = (x_mm.copy(), forces.copy(), load)
        return load

    def sample(self, points: PointSources, x_mm, array) -> np.ndarray:
        """``U = S u`` at the points (n, 2) from a local array of W (every rank gets all)."""
        if self.stream is not None:
            return self.stream.sample(self.edges.fluxes(array), x_mm)
        return points.sample(array)


def _without_stored_zeros(A, comm):
    """A copy of the assembled AIJ matrix ``A`` without its explicitly stored zeros (same
    layout over the ranks: each rank's rows, global column indices)."""
    from petsc4py import PETSc

    ai, aj, av = A.getValuesCSR()
    rows = len(ai) - 1
    keep = av != 0.0
    row_of = np.repeat(np.arange(rows), np.diff(ai))
    counts = np.bincount(row_of[keep], minlength=rows)
    new_ai = np.concatenate([[0], np.cumsum(counts)]).astype(PETSc.IntType)
    M = PETSc.Mat().createAIJ(size=A.getSizes(), csr=(new_ai, aj[keep].astype(PETSc.IntType),
                                                      av[keep]), comm=comm)
    M.assemble()
    return M


class PressureGauge:
    """The pressure correction ``g`` of the adjoint stream-function spreading: with ``d`` the
    load the basis spreading would add (``(Wᵀ − Sᵀ) F``), ``g`` solves the least squares
    ``B M⁻¹ Bᵀ g = B M⁻¹ d`` (``Bᵀ`` the pressure columns of the constrained operator, ``M``
    the lumped velocity mass), and ``p = p_S + g``. Here ``Bᵀ`` is assembled as the mixed-space
    form ``−(p, ∇·v)`` with the boundary conditions (Dirichlet rows zero), the normal matrix is
    ``N = Bᵀᵀ M⁻¹ Bᵀ`` plus the identity on the velocity unknowns (so the whole mixed matrix is
    regular; the velocity part of the solution is zero), factorised once with MUMPS."""

    def __init__(self, W, bcs, dx, comm):
        import ufl
        from dolfinx import fem
        from dolfinx.fem import petsc as fem_petsc
        from petsc4py import PETSc

        u, p = ufl.TrialFunctions(W)
        v, q = ufl.TestFunctions(W)
        B = fem_petsc.assemble_matrix(fem.form(-p * ufl.div(v) * dx), bcs=bcs, diagonal=0.0)
        B.assemble()
        # The mixed space's sparsity pattern holds every pair of a cell's unknowns, the
        # velocity-velocity and pressure-pressure zeros included; a product with those stored
        # zeros fills N with 10.9 M structural entries on the paper mesh (0.5 M real ones) and
        # made a gauge solve 3.3× a Stokes back-solve. Drop them first (on one rank: the
        # rebuilt matrix is refused by PETSc in parallel, error 63, not yet understood; there
        # the gauge keeps the full pattern and is only slower).
        self.B = _without_stored_zeros(B, comm) if comm.size == 1 else B
        mass = fem_petsc.assemble_matrix(fem.form(ufl.inner(u, v) * dx))
        mass.assemble()
        ones, lumped = mass.createVecs()
        ones.set(1.0)
        mass.mult(ones, lumped)  # row sums: the lumped mass of velocity unknowns, 0 for p
        V, velocity_dofs = W.sub(0).collapse()
        n_owned = W.dofmap.index_map.size_local * W.dofmap.index_map_bs
        is_velocity = np.zeros(n_owned, dtype=bool)
        velocity_dofs = np.asarray(velocity_dofs)
        is_velocity[velocity_dofs[velocity_dofs < n_owned]] = True
        weights = lumped.copy()  # owned entries only (no ghosts)
        weights.array[:] = np.where(is_velocity, 1.0 / np.where(is_velocity, lumped.array, 1.0), 0.0)
        self.weights = weights
        scaled = self.B.copy()
        scaled.diagonalScale(L=weights)
        self.N = self.B.transposeMatMult(scaled)
        identity = weights.copy()
        identity.array[:] = is_velocity.astype(float)
        # N has no velocity entries of its own (once B is without its stored zeros): add the
        # identity as a matrix of its own pattern (inserting it into N entry by entry would
        # reallocate N 53 570 times: about a minute on the paper mesh).
        eye = PETSc.Mat().createAIJ(size=self.N.getSizes(), nnz=1, comm=comm)
        eye.setDiagonal(identity)
        eye.assemble()
        self.N.axpy(1.0, eye, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
        self.N.assemble()
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setOptionsPrefix(f"gauge_{id(self)}_")
        # AMD order (ICNTL(7) = 0): MUMPS's automatic choice for N is PORD, whose analysis of
        # this matrix took 9-10 s of the server's set-up on the paper mesh (AMD: 0.4 s, a
        # factor of the same size; docs/BENCHMARKS.md, "2026-12-18 (evening): the FEniCSx
        # server's trial").
        PETSc.Options()[f"gauge_{id(self)}_mat_mumps_icntl_7"] = 0
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        self.ksp.setOperators(self.N)
        self.ksp.setUp()
        self.rhs, self.g = self.N.createVecs()
        from dolfinx import la

        self._d = la.create_petsc_vector(W.dofmap.index_map, W.dofmap.index_map_bs)  # ghosted

    def load(self, transfer, points, x_mm, forces):
        """``B M⁻¹ d`` of the forces at the points (the right-hand side of ``g``), a new
        vector; ``points`` must be located and tabulated (the basis spreading is part of
        ``d``)."""
        from petsc4py import PETSc

        d = self._d
        with d.localForm() as loc:
            loc.set(0.0)
            points.spread(forces, loc.array)
            loc.array[:] -= transfer.stream_load(x_mm, forces)
        d.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        d.pointwiseMult(d, self.weights)
        rhs = self.rhs.duplicate()
        self.B.multTranspose(d, rhs)
        return rhs

    def solve(self, rhs):
        """``g = N⁻¹ rhs`` (a new vector; its velocity part is zero)."""
        g = self.g.duplicate()
        self.ksp.solve(rhs, g)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise RuntimeError(f"the pressure gauge solve failed (PETSc reason {reason})")
        return g

    def functional(self, ell):
        """``ℓᵀ g`` as a function of the load: ``g ↦ ℓᵀ N⁻¹ rhs = zᵀ rhs`` with ``z = N⁻¹ ℓ``
        (N is symmetric), ``z`` computed once. A linear functional of the pressure (the inlet
        pressure) of a trial then costs a dot product instead of a solve."""
        z = self.solve(ell)
        return lambda rhs: z.dot(rhs)

    def correct(self, transfer, points, x_mm, forces, target):
        """Add ``g`` of the forces at the points to the pressure of ``target`` (a Function of
        W)."""
        target.vector.axpy(1.0, self.solve(self.load(transfer, points, x_mm, forces)))
        target.x.scatter_forward()
