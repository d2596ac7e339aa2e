"""The dolfinx fluid solver behind the FEniCSx side of the ``FluidSolver`` trait
(``rust-coupling/src/fluid.rs``): Navier–Stokes in the half channel (or the full one,
``derived.domain``) with point forces from the membrane (Eqs. 12–14, 18 of the paper; docs/PHYSICS.md §3–4; docs/ARCHITECTURE.md "Discretisation details").

Weak form. Multiply the momentum equation ``ρ(∂u/∂t + u·∇u) = ∇·σ + Σ_j F_j δ(x − X_j)``,
``σ = −pI + σ_visc(u)``, by a velocity test function v vanishing where u is prescribed, and the
continuity equation ``∇·u = 0`` by a pressure test function q; integrate by parts:

    ρ(∂u/∂t + u·∇u, v) + (σ_visc(u), ∇v) − (p, ∇·v) − (q, ∇·u)
        = Σ_j F_j·v(X_j) + ∫_Γ (σ_visc(u) − pI)n·v ds.

The boundary term vanishes: v = 0 on the inlet and the walls; on the symmetry plane (half
channel only) v_y = 0 and the tangential stress is zero (Eq. 14); on the outlet ``σ_visc n − p n = 0``. With the gradient
form ``σ_visc = μ∇u`` that is ``μ∂u/∂n − pn = 0``, i.e. Eq. 13 (``n·∇u = 0``, p = 0) exactly;
with the symmetric form ``σ_visc = 2μD(u)`` it is zero traction (docs/PHYSICS.md §4; ``fluid.viscous_form``).

Time (``fluid.time_scheme``): BDF1 ``ρ/dt (u − uⁿ)``, or variable-step BDF2 with
``ω = dt/dt_prev``: ``ρ/dt [c₀u − c₁uⁿ − c₂uⁿ⁻¹]``, ``c₀ = (1+2ω)/(1+ω)``, ``c₁ = 1+ω``,
``c₂ = −ω²/(1+ω)`` (1.5, 2, −0.5 at constant dt); BDF1 on the first step.
Inertia (``fluid.inertia``): ``none`` drops ``ρ∂u/∂t`` and convection (Stokes each step);
``unsteady`` keeps ``ρ∂u/∂t``; ``full`` adds convection **semi-implicitly**, ``ρ((w·∇)u, v)``
with ``w`` extrapolated from the committed steps (``w = uⁿ`` after BDF1, ``(1+ω)uⁿ − ωuⁿ⁻¹``
with BDF2): the step stays linear, and its matrix is the same for every coupling iteration
of a step (one factorisation per step). The inertia used is the case's resolved one
(``derived.inertia`` of the resolved case: Rust resolves ``auto``). The steady single-phase flow is solved with Newton
(``NonlinearProblem`` + ``NewtonSolver``) when ``inertia = "full"``, as Stokes otherwise.

Boundary conditions, by facet markers (topologically, docs/PHYSICS.md §4): inlet Eq. 12
``u = (3/2 V̄ (1 − y²/Hs²), 0)`` interpolated at the velocity DOFs of the inlet facets (over
``−Hs..Hs`` in the full channel: twice the half channel's flow rate); symmetry ``u_y = 0``
(half channel; the full channel has no symmetry facets); wall ``u = 0`` (both walls of the
full channel), applied last so that it wins at the corners.

Quadrature: 4×4 Gauss points per cell (``quadrature_degree = 6``), 4 per facet for the inlet
pressure ``p_in = (1/h) ∫_inlet p dy``, ``h`` the inlet height (``Hs``, or ``2Hs`` full).

Units: inside, lengths are mm, times s, masses mg (``UNITS``), so that ρ, μ, V̄, p and F are
all of order 1–100 in the seed case; everything in and out of the public methods is SI.

Linear algebra: PETSc KSP ``preonly`` with MUMPS; LDLᵀ (PC ``cholesky``, the matrix marked
symmetric) when the step matrix is symmetric, LU otherwise. The matrix is assembled and
factorised again only when it changes: dt or the BDF coefficient, or (``full``) each step.

**Factors that depend on the matrix only.** MUMPS's analysis (ordering, scaling, the choice
of 2×2 pivots) reads the matrix *values*, and PETSc redoes only the numeric factorisation when
a matrix of the same sparsity pattern comes back. So the factors of a step's matrix depended
on the first matrix this solver ever factorised: a restarted server (whose first matrix is
that of the restart step) gave ΔP 1e-13 away from the uninterrupted run. Now every new KSP
is first analysed on one canonical matrix of the case (dt = ``time.dt``, BDF1 coefficients, no
advecting velocity) and every matrix after it is a numeric refactorisation on that analysis.
A matrix far from the canonical one (dt thousands of times smaller: MUMPS's workspace
estimate no longer fits, INFOG(1) = −9) is factorised on an analysis of its own instead, in a
fresh KSP, and the next matrix gets the canonical analysis again. Either way the solution of
a step is a function of the step's matrix and the case alone, in any process, after any
history (a restart, a failure). It costs one extra factorisation per KSP.

**Failures leave the state unchanged.** A trial is solved into a scratch function and kept
only if the solve succeeds; a failed solve (e.g. a factorisation that breaks down at a
tiny dt) discards the KSP, whose factorisation PETSc keeps in its failed state, and the next
solve builds a fresh one. :meth:`FluidSolver.set_state` checks the whole state before it
changes anything.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc

from . import discretisations
from .case import Case, CaseError, load
from .discretisations import Terms
from .mesh import MARKERS, MeshError, checksum, compare_checksum, read_channel_mesh
from .point_sources import PointSources
from .transfer import PressureGauge, Transfer


class UNITS:
    """SI value × factor = internal value (mm, s, mg)."""

    length = 1e3
    velocity = 1e3
    density = 1e-3
    viscosity = 1e3
    pressure = 1e3
    #: force per unit depth, N/m = kg/s²
    line_force = 1e6


class FluidSolveError(RuntimeError):
    """A solve that failed (factorisation, Newton divergence, misuse of the step protocol)."""


class StateError(ValueError):
    """A state (a checkpoint) that does not fit this solver: a missing key, a wrong shape."""


#: MUMPS's elimination order (ICNTL(7)): PORD. MUMPS's automatic choice (7) picks AMF for the
#: step matrix; on the paper mesh PORD's factor has 3.61 M entries against AMF's 4.36 M
#: (docs/BENCHMARKS.md, "2026-12-18 (evening): the FEniCSx server's trial"). Debian's MUMPS
#: has no METIS (asked for, 5, it uses PORD: INFOG(7) = 4); SCOTCH (3) gives PORD's factor.
MUMPS_ORDERING = 4


def _set_direct_solver(ksp, symmetric: bool):
    """A direct solve with MUMPS, LDLᵀ (``symmetric``) or LU, in PORD order. The KSP must have
    an options prefix of its own: the ordering goes into PETSc's options under it."""
    prefix = ksp.getOptionsPrefix()
    if not prefix:
        raise ValueError("_set_direct_solver: the KSP needs an options prefix of its own")
    PETSc.Options()[f"{prefix}mat_mumps_icntl_7"] = MUMPS_ORDERING
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("cholesky" if symmetric else "lu")
    pc.setFactorSolverType("mumps")


class FluidSolver:
    """The fluid of one resolved case (:mod:`.case`) on the mesh in ``mesh_dir``; every method
    is collective (all ranks call it with the same arguments) and returns its result on every
    rank. With ``mesh_checksum`` (the ``mesh_checksum.json`` of the case's mesh, as the Rust
    side computes it) the loaded mesh must match it to 1e-12, or :class:`MeshError` names the
    mesh file and the differing entries."""

    def __init__(self, case: Case, mesh_dir, comm=MPI.COMM_WORLD, mesh_checksum=None):
        self.case, self.comm = case, comm
        self.cm = read_channel_mesh(mesh_dir, comm)
        if (self.cm.nx, self.cm.ny) != (case.mesh.nx, case.mesh.ny):
            raise MeshError(
                f"{self.cm.path}: mesh is {self.cm.nx}×{self.cm.ny} cells but {case.source}"
                f" says mesh.nx = {case.mesh.nx}, mesh.ny = {case.mesh.ny}"
            )
        if self.cm.domain != case.domain:
            raise MeshError(
                f"{self.cm.path}: a mesh of the {self.cm.domain} channel but {case.source}"
                f" resolves channel.domain to {case.domain!r} (derived.domain): write the mesh"
                " again with `capsule mesh`"
            )
        if mesh_checksum is not None:
            diffs = compare_checksum(checksum(self.cm), mesh_checksum)
            if diffs:
                raise MeshError(
                    f"{self.cm.path}: not the mesh of {case.source} (checksum differs: "
                    + "; ".join(diffs[:6]) + ("; …" if len(diffs) > 6 else "") + ")")
        self.disc = discretisations.get(case.fluid.discretisation)
        self.inertia = case.inertia
        msh = self.cm.msh
        self.W = fem.FunctionSpace(msh, self.disc.mixed_element(msh.ufl_cell()))
        self.V, _ = self.W.sub(0).collapse()

        f = case.fluid
        self.rho = fem.Constant(msh, PETSc.ScalarType(f.density * UNITS.density))
        self.mu = fem.Constant(msh, PETSc.ScalarType(f.viscosity * UNITS.viscosity))
        self.hs = case.channel.hs * UNITS.length
        self.vbar = case.flow.mean_velocity * UNITS.velocity

        self.w = fem.Function(self.W, name="trial")
        self._w_try = fem.Function(self.W, name="attempt")
        self.w_n = fem.Function(self.W, name="committed")
        self.w_nm1 = fem.Function(self.W, name="previous")
        self.points = PointSources(self.cm, self.W, pressure_gradients=self.disc.stabilised)
        ch = case.channel
        self.transfer = Transfer(
            case.sampling, case.spreading, self.cm, self.W,
            lambda x: ch.height(x / UNITS.length) * UNITS.length,
            lambda x: ch.slope(x / UNITS.length),
            stream_spline=case.coupling.stream_spline,
        )
        self._x_mm = np.empty((0, 2))
        self._pressure_gauge = None
        self._gauge_inlet = None  # ℓᵀ N⁻¹ of the inlet pressure (PressureGauge.functional)
        self._trial_gauge_load = None  # the last trial's gauge load
        self._pending_gauge_load = None  # the committed step's, not yet added to w_n
        self._build_bcs()
        self._build_step_forms()
        self.dx = ufl.Measure(
            "dx", domain=msh, metadata={"quadrature_degree": self.disc.quadrature_degree}
        )
        self._ds = ufl.Measure(
            "ds",
            domain=msh,
            subdomain_data=self.cm.facets,
            metadata={"quadrature_degree": self.disc.quadrature_degree},
        )
        self._inlet_p = {}
        self._steady = None
        self._writer = None
        self._restored_at = None  # the step of the checkpoint set_state restored, if any
        self.committed_steps, self.t, self.last_dt = 0, 0.0, None
        self._trial_dt = None
        self._matrix_key = None

    # ---- set-up ------------------------------------------------------------------------

    def _build_bcs(self):
        W, V, cm = self.W, self.V, self.cm
        hs, vbar = self.hs, self.vbar
        self.u_inlet = fem.Function(V)
        self.u_inlet.interpolate(
            lambda x: np.stack([1.5 * vbar * (1.0 - (x[1] / hs) ** 2), np.zeros(x.shape[1])])
        )
        zero_v = fem.Function(V)
        V1, _ = W.sub(0).sub(1).collapse()
        zero_v1 = fem.Function(V1)
        fdim = cm.msh.topology.dim - 1
        d_in = fem.locate_dofs_topological((W.sub(0), V), fdim, cm.facets_of("inlet"))
        d_sym = fem.locate_dofs_topological((W.sub(0).sub(1), V1), fdim, cm.facets_of("symmetry"))
        d_wall = fem.locate_dofs_topological((W.sub(0), V), fdim, cm.facets_of("wall"))
        # Order matters where sets meet: the last one wins (wall at the wall corners).
        self.bcs = [
            fem.dirichletbc(self.u_inlet, d_in, W.sub(0)),
            fem.dirichletbc(zero_v1, d_sym, W.sub(0).sub(1)),
            fem.dirichletbc(zero_v, d_wall, W.sub(0)),
        ]

    def viscous_stress(self, u):
        if self.case.fluid.viscous_form == "gradient":
            return self.mu * ufl.grad(u)
        return 2.0 * self.mu * ufl.sym(ufl.grad(u))

    def residual(self, u, p, v, q, dx, mass, history, advecting):
        """The residual form of the module docs without the point forces."""
        r = (
            ufl.inner(self.viscous_stress(u), ufl.grad(v)) * dx
            - p * ufl.div(v) * dx
            - q * ufl.div(u) * dx
        )
        r += mass * ufl.inner(u, v) * dx
        if history is not None:
            r -= ufl.inner(history, v) * dx
        if advecting is not None:
            r += self.rho * ufl.inner(ufl.dot(ufl.grad(u), advecting), v) * dx
        s = self.disc.stabilisation(
            Terms(u, p, v, q, self.rho, self.mu, mass, history, advecting, self.viscous_stress, dx)
        )
        return r if s is None else r + s

    def _build_step_forms(self):
        msh = self.cm.msh
        dx = ufl.Measure(
            "dx", domain=msh, metadata={"quadrature_degree": self.disc.quadrature_degree}
        )
        c = lambda v: fem.Constant(msh, PETSc.ScalarType(v))  # noqa: E731
        self.inv_dt, self.c0, self.c1, self.c2 = c(0.0), c(1.0), c(1.0), c(0.0)
        self.e1, self.e2 = c(1.0), c(0.0)
        u, p = ufl.TrialFunctions(self.W)
        v, q = ufl.TestFunctions(self.W)
        u_n, u_nm1 = ufl.split(self.w_n)[0], ufl.split(self.w_nm1)[0]
        unsteady = self.inertia != "none"
        mass = self.rho * self.c0 * self.inv_dt if unsteady else c(0.0)
        history = self.rho * self.inv_dt * (self.c1 * u_n + self.c2 * u_nm1)
        history = history if unsteady else ufl.as_vector([c(0.0), c(0.0)])
        advecting = self.e1 * u_n + self.e2 * u_nm1 if self.inertia == "full" else None
        form = self.residual(u, p, v, q, dx, mass, history, advecting)
        lhs = ufl.lhs(form)
        #: whether the step matrix reads the committed state (the advecting velocity of
        #: ``full``), not only the constants: then its lifting changes at every step
        self._matrix_reads_state = any(
            c in (self.w_n, self.w_nm1) for c in lhs.coefficients())
        self.a_step = fem.form(lhs)
        self.L_step = fem.form(ufl.rhs(form))
        # Without stabilisation the right-hand side is the history alone,
        # ρ/dt (c₁uⁿ + c₂uⁿ⁻¹, v) = ρ/dt M (c₁wⁿ + c₂wⁿ⁻¹): a product with the mass matrix
        # (without the mixed pattern's stored zeros) instead of a form's assembly a step. On
        # one rank (the matrix without its stored zeros is refused in parallel, transfer.py).
        self._history_mass = None
        if unsteady and not self.disc.stabilised and self.comm.size == 1:
            from .transfer import _without_stored_zeros

            M = fem_petsc.assemble_matrix(fem.form(ufl.inner(u, v) * dx))
            M.assemble()
            self._history_mass = _without_stored_zeros(M, self.comm)
            M.destroy()
            self._history_w = self._history_mass.createVecRight()
        self.symmetric = self.disc.symmetric(convective=self.inertia == "full")
        self.A = fem_petsc.create_matrix(self.a_step)
        self.b = fem_petsc.create_vector(self.L_step)
        # The right-hand side without the point forces (the committed state's history and the
        # lifting of the boundary values) changes once per step, not per coupling iteration.
        self._b_base = fem_petsc.create_vector(self.L_step)
        self._base_key = None
        # The lifting −A g of the boundary values: a function of the step matrix alone, which
        # at a constant dt stays the same for the whole run (unless it reads the state).
        self._lifting = fem_petsc.create_vector(self.L_step)
        self._lifting_key = None
        self._generation = 0  # bumped whenever the committed state changes
        self.ksp = None
        self._new_ksp()

    def _new_ksp(self):
        """A fresh KSP (the old one, if any, destroyed), not yet analysed."""
        if self.ksp is not None:
            self.ksp.destroy()
        self.ksp = PETSc.KSP().create(self.comm)
        self.ksp.setOptionsPrefix(f"fluid_{id(self)}_")
        _set_direct_solver(self.ksp, self.symmetric)
        #: which matrix the KSP's analysis was made on: None (not yet), "canonical", "own"
        self._analysis = None
        self._matrix_key = None

    # ---- the step --------------------------------------------------------------------

    def _coefficients(self, dt):
        """BDF coefficients (c₀, c₁, c₂) and extrapolation (e₁, e₂) for a step of size dt."""
        if self.case.fluid.time_scheme == "bdf1" or self.committed_steps == 0:
            return (1.0, 1.0, 0.0), (1.0, 0.0)
        om = dt / self.last_dt
        return ((1 + 2 * om) / (1 + om), 1 + om, -(om**2) / (1 + om)), (1 + om, -om)

    def _set_coefficients(self, dt, c, e):
        self.inv_dt.value, (self.c0.value, self.c1.value, self.c2.value) = 1.0 / dt, c
        self.e1.value, self.e2.value = e

    def _factorise(self):
        """Assemble the step matrix at the current coefficients and factorise it."""
        self.A.zeroEntries()
        fem_petsc.assemble_matrix(self.A, self.a_step, bcs=self.bcs)
        self.A.assemble()
        if self.symmetric:
            self.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
            self.A.setOption(PETSc.Mat.Option.SYMMETRY_ETERNAL, True)
        self.ksp.setOperators(self.A)
        self.ksp.setUp()

    def _matrix_key_of(self, dt, c0):
        if self.inertia == "none":
            return ("stokes",)
        if self.inertia == "full":
            return (dt, c0, self.committed_steps)
        return (dt, c0)

    def _prepare(self, dt):
        """Set the coefficients of a step of size dt and factorise its matrix if it changed:
        numerically, on the analysis of the canonical matrix (module docs)."""
        c, e = self._coefficients(dt)
        key = self._matrix_key_of(dt, c[0])
        if key != self._matrix_key:
            if self._analysis != "canonical":
                self._new_ksp()
                self._set_coefficients(self.case.time.dt, (1.0, 1.0, 0.0), (0.0, 0.0))
                self._factorise()
                self._analysis = "canonical"
            self._set_coefficients(dt, c, e)
            self._factorise()
            self._matrix_key = key
        else:
            self._set_coefficients(dt, c, e)

    def _refactorise_on_its_own_analysis(self):
        """The canonical analysis did not suit this matrix (MUMPS's workspace estimate is too
        small at an extreme dt, INFOG(1) = −9): factorise it on an analysis of its own, in a
        fresh KSP. Still a function of the matrix alone; the next matrix gets the canonical
        analysis again."""
        key, coefficients = self._matrix_key, (self.inv_dt.value, self.c0.value, self.c1.value,
                                               self.c2.value, self.e1.value, self.e2.value)
        self._new_ksp()
        inv_dt, c0, c1, c2, e1, e2 = coefficients
        self.inv_dt.value, self.c0.value, self.c1.value, self.c2.value = inv_dt, c0, c1, c2
        self.e1.value, self.e2.value = e1, e2
        self._factorise()
        self._analysis, self._matrix_key = "own", key

    def _assemble_rhs(self, forces_internal):
        """``b = L(committed state) − A g`` (cached per step size and committed state) plus
        the point forces, then the ghost sums and the boundary values."""
        key = (self.inv_dt.value.item(), self.c0.value.item(), self.c1.value.item(),
               self.c2.value.item(), self.e1.value.item(), self.e2.value.item(), self._generation)
        if key != self._base_key:
            lifting_key = key[:-1] + ((self._generation,) if self._matrix_reads_state else ())
            if lifting_key != self._lifting_key:
                with self._lifting.localForm() as loc:
                    loc.set(0.0)
                fem_petsc.apply_lifting(self._lifting, [self.a_step], bcs=[self.bcs])
                self._lifting_key = lifting_key
            if self._history_mass is not None:
                scale = self.rho.value * self.inv_dt.value
                self._history_w.array[:] = scale * (self.c1.value * self.w_n.x.array
                                                    + self.c2.value * self.w_nm1.x.array)
                self._history_mass.mult(self._history_w, self._b_base)
            else:
                with self._b_base.localForm() as loc:
                    loc.set(0.0)
                fem_petsc.assemble_vector(self._b_base, self.L_step)
            with self._b_base.localForm() as loc, self._lifting.localForm() as lifting:
                loc.array[:] += lifting.array
            self._base_key = key
        b = self.b
        with b.localForm() as loc, self._b_base.localForm() as base:
            loc.array[:] = base.array
            self.transfer.spread(self.points, self._x_mm, forces_internal, loc.array)
            if self.disc.stabilised:
                self.points.spread_to_pressure(
                    self._point_force_weights(), forces_internal, loc.array
                )
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(b, self.bcs)

    def _point_force_weights(self):
        """The stabilisation's weights of the point forces in the pressure rows (see
        ``discretisations/q1_q1_gls.py``), at the current points, for every point."""
        n = self.points.count
        mass = self.rho.value * self.c0.value * self.inv_dt.value if self.inertia != "none" else 0.0
        speed = np.zeros(n)
        if self.inertia == "full":
            w = self.e1.value * self.w_n.x.array + self.e2.value * self.w_nm1.x.array
            speed = np.linalg.norm(self.points.sample(w), axis=1)
        diameter = np.ones(n)
        diameter[self.points.mine] = self.points.diameter
        return self.disc.point_force_weights(mass, self.mu.value, self.rho.value, diameter, speed)

    def _gauge(self) -> PressureGauge:
        """The pressure correction of the adjoint stream-function spreading (built once)."""
        if self._pressure_gauge is None:
            self._pressure_gauge = PressureGauge(self.W, self.bcs, self.dx, self.comm)
        return self._pressure_gauge

    def _solve(self, target):
        self.ksp.solve(self.b, target.vector)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise FluidSolveError(f"the direct solve failed (PETSc reason {reason})")
        target.x.scatter_forward()

    @staticmethod
    def _check_points(name, a, n=None):
        a = np.asarray(a, dtype=float)
        if a.ndim != 2 or a.shape[1] != 2 or (n is not None and len(a) != n):
            raise ValueError(f"{name}: expected an (n, 2) array, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: non-finite value at row {np.flatnonzero(~np.isfinite(a).all(1))[0]}")
        return a

    def solve_step(self, dt, positions, forces):
        """Trial solve of a step of size ``dt`` (s) from the committed state with point forces
        ``forces`` (N/m, (n,2)) at ``positions`` (m, (n,2)). Returns the velocities at the
        positions (m/s, (n,2)) and the inlet pressure (Pa). On any failure the committed
        state and the previous trial are as they were (module docs)."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r}: expected a finite value > 0")
        x = self._check_points("positions", positions)
        f = self._check_points("forces", forces, len(x))
        self._x_mm = x * UNITS.length
        self.points.set_points(self._x_mm)  # a point outside raises here, harmlessly
        forces = f * UNITS.line_force
        try:
            self._prepare(float(dt))
            self._assemble_rhs(forces)
            try:
                self._solve(self._w_try)
            except FluidSolveError:
                if self._analysis != "canonical":
                    raise
                self._refactorise_on_its_own_analysis()
                self._solve(self._w_try)
            # The pressure gauge changes the pressure only, never the velocity, and no later
            # step reads the pressure: a trial reports its inlet pressure through the
            # gauge's precomputed functional; the gauge itself is solved once, at commit.
            load = None
            p_gauge = 0.0
            if self.transfer.adjoint_stream_function and len(x):
                load = self._gauge().load(self.transfer, self.points, self._x_mm, forces)
                p_gauge = self._gauge_inlet_pressure(load)
            u = self.transfer.sample(self.points, self._x_mm, self._w_try.x.array) / UNITS.velocity
            p = self.inlet_pressure(self._w_try) + p_gauge
            if not (np.all(np.isfinite(u)) and np.isfinite(p)):
                raise FluidSolveError(f"the step of dt = {dt!r} s gave a non-finite "
                                      "velocity or inlet pressure")
        except Exception:
            self._new_ksp()  # a failed factorisation stays failed in PETSc: start afresh
            raise
        self.w.x.array[:] = self._w_try.x.array
        self._trial_dt = float(dt)
        self._trial_gauge_load = load
        return u, p

    def _gauge_inlet_pressure(self, load) -> float:
        """The inlet pressure (Pa) of the gauge ``g`` of a load, without solving for ``g``."""
        if self._gauge_inlet is None:
            q = ufl.TestFunctions(self.W)[1]
            ell = fem_petsc.assemble_vector(fem.form(q * self._ds(MARKERS["inlet"])))
            ell.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            self._gauge_inlet = self._gauge().functional(ell)
        return self._gauge_inlet(load) / self.cm.inlet_height / UNITS.pressure

    def commit(self):
        """Accept the last trial as ``uⁿ⁺¹``. Its pressure gauge is not solved here: no step
        reads the committed pressure, so the gauge is added to ``w_n`` only when something
        reads it (:meth:`committed`: the fields, a checkpoint), once. The pressure of
        ``w_nm1`` may lack its gauge; it is never read."""
        if self._trial_dt is None:
            raise FluidSolveError("commit() without a trial solve_step()")
        self.w_nm1.x.array[:] = self.w_n.x.array
        self.w_n.x.array[:] = self.w.x.array
        self._pending_gauge_load = self._trial_gauge_load
        self._trial_gauge_load = None
        self._generation += 1
        self.last_dt = self._trial_dt
        self.t += self._trial_dt
        self.committed_steps += 1
        self._trial_dt = None

    def committed(self):
        """The committed state ``w_n`` with its pressure complete (the committed step's gauge
        solved and added now, if it was not yet)."""
        if self._pending_gauge_load is not None:
            g = self._gauge().solve(self._pending_gauge_load)
            self.w_n.vector.axpy(1.0, g)
            self.w_n.x.scatter_forward()
            self._pending_gauge_load = None
        return self.w_n

    def rewind(self):
        """Drop the last trial (the committed state is unchanged)."""
        self._trial_dt = None
        self._trial_gauge_load = None

    def inlet_pressure(self, w) -> float:
        """``p_in = (1/h) ∫_inlet p dy`` of the mixed function w, in Pa (summed over ranks): the
        mean over the inlet, of height ``h = Hs`` (half channel) or ``2Hs`` (full)."""
        if id(w) not in self._inlet_p:
            self._inlet_p[id(w)] = fem.form(ufl.split(w)[1] * self._ds(MARKERS["inlet"]))
        local = fem.assemble_scalar(self._inlet_p[id(w)])
        height = self.cm.inlet_height
        return self.comm.allreduce(local, op=MPI.SUM) / height / UNITS.pressure

    # ---- initial and steady states --------------------------------------------------

    def initialise(self):
        """t = 0: rest (the paper) or the steady single-phase flow, as ``flow.initial`` says."""
        if self.case.flow.initial == "steady":
            self.w_n.x.array[:] = self.steady_state().x.array
        else:
            self.w_n.x.array[:] = 0.0
        self.w_nm1.x.array[:] = self.w_n.x.array
        self.w.x.array[:] = self.w_n.x.array
        self._generation += 1
        self._pending_gauge_load = None
        self.committed_steps, self.t, self.last_dt, self._trial_dt = 0, 0.0, None, None

    def steady_state(self):
        """The steady single-phase flow (no capsule): Stokes, or Navier–Stokes by Newton when
        ``inertia = "full"``. Computed once."""
        if self._steady is not None:
            return self._steady
        W, dx = self.W, self.dx
        ws = fem.Function(W, name="steady")
        u, p = ufl.TrialFunctions(W)
        v, q = ufl.TestFunctions(W)
        zero = fem.Constant(self.cm.msh, PETSc.ScalarType(0.0))
        stokes = self.residual(u, p, v, q, dx, zero, None, None)
        rhs = ufl.inner(ufl.as_vector([zero, zero]), v) * dx
        sym = self.disc.symmetric(convective=False)
        problem = fem_petsc.LinearProblem(
            ufl.lhs(stokes), rhs, bcs=self.bcs, u=ws,
            petsc_options={"ksp_type": "preonly", "pc_type": "cholesky" if sym else "lu",
                           "pc_factor_mat_solver_type": "mumps"},
        )
        if sym:
            problem.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        problem.solve()
        if self.inertia == "full":
            from dolfinx.nls.petsc import NewtonSolver

            us, ps = ufl.split(ws)
            F = self.residual(us, ps, v, q, dx, zero, None, us)
            nl = fem_petsc.NonlinearProblem(F, ws, bcs=self.bcs)
            newton = NewtonSolver(self.comm, nl)
            newton.convergence_criterion = "incremental"
            # converged when the Newton update is below 1e-12 of the Stokes solution (or has
            # dropped by 1e-12 from the first update)
            newton.rtol, newton.max_it = 1e-12, 25
            newton.atol = 1e-12 * ws.vector.norm()
            _set_direct_solver(newton.krylov_solver, False)
            try:
                newton.solve(ws)
            except RuntimeError as e:
                raise FluidSolveError(f"steady Navier–Stokes (Newton) failed: {e}") from None
        ws.x.scatter_forward()
        self._steady = ws
        return ws

    def single_phase_pressure(self) -> float:
        """The steady single-phase inlet pressure at the case's Re (Pa)."""
        return self.inlet_pressure(self.steady_state())

    # ---- output and checkpoints -----------------------------------------------------

    def write_fields(self, out_dir, step: int, t: float):
        """Committed u (m/s) and p (Pa) at time t into ``out_dir/fields/fields.xdmf`` (after a
        :meth:`set_state`, into ``fields_restart_NNNNNN.xdmf``: see :mod:`.output`)."""
        from .output import FieldWriter

        if self._writer is None or self._writer.out_dir != Path(out_dir):
            self._writer = FieldWriter(self, Path(out_dir), self._restored_at)
        self._writer.write(self.committed(), step, t)

    def state(self) -> dict:
        """The committed state as numpy arrays (owned DOFs of this rank; restorable with
        :meth:`set_state` on the same mesh, discretisation and number of ranks)."""
        n = self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs
        return {
            "w_n": self.committed().x.array[:n].copy(),
            "w_nm1": self.w_nm1.x.array[:n].copy(),
            "committed_steps": np.array(self.committed_steps),
            "t": np.array(self.t),
            "last_dt": np.array(np.nan if self.last_dt is None else self.last_dt),
        }

    def set_state(self, state: dict):
        """Make ``state`` (of :meth:`state`) the committed state. Everything is checked first:
        a missing key or a wrong shape raises :class:`StateError` and changes nothing."""
        n = self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs
        missing = [k for k in ("w_n", "w_nm1", "committed_steps", "t", "last_dt")
                   if k not in state]
        if missing:
            raise StateError(f"no {', '.join(map(repr, missing))} in the state "
                             f"(it has {sorted(state)})")
        arrays = {}
        for key in ("w_n", "w_nm1"):
            a = np.asarray(state[key], dtype=float)
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise StateError(f"state[{key!r}]: expected {n} finite values, got shape "
                                 f"{a.shape}")
            arrays[key] = a
        scalars = {}
        for key in ("committed_steps", "t", "last_dt"):
            a = np.asarray(state[key])
            if a.shape != () or a.dtype.kind not in "iuf":
                raise StateError(f"state[{key!r}]: expected a number, got {a!r}")
            scalars[key] = a.item()
        steps, t, dt = int(scalars["committed_steps"]), float(scalars["t"]), float(scalars["last_dt"])
        if steps < 0 or steps != scalars["committed_steps"] or not np.isfinite(t) or \
                not (np.isnan(dt) or dt > 0):
            raise StateError(f"state: committed_steps = {scalars['committed_steps']!r}, t = {t!r},"
                             f" last_dt = {dt!r}: expected an integer ≥ 0, a finite t and a "
                             "last_dt > 0 (or NaN before the first step)")
        for key, fn in (("w_n", self.w_n), ("w_nm1", self.w_nm1)):
            fn.x.array[:n] = arrays[key]
            fn.x.scatter_forward()
        self.committed_steps = steps
        self._restored_at, self._writer = self.committed_steps, None
        self.t = t
        self.last_dt = None if np.isnan(dt) else dt
        self._trial_dt, self._matrix_key = None, None
        self._pending_gauge_load = None
        self._generation += 1

    def name(self) -> str:
        return f"fenicsx {self.disc.name}"


def main(argv=None):
    """``python -m fenicsx_fluid.solver CASE MESH_DIR [--step]``: CASE a resolved case JSON
    (``capsule check CASE --json > case.json``) or a case file (resolved by the capsule
    binary, :func:`.case.resolve`). Print (JSON) the steady
    single-phase inlet pressure of the case and, with ``--step``, the inlet pressure and the
    sampled velocities of one step from it with the pre-stressed capsules of the case (every
    ``[capsule]``/``[[capsule]]`` table, their points concatenated) as the load (a check of parallel runs: every rank count must print the
    same numbers). Exit code 2 on a bad case or mesh."""
    argv = sys.argv[1:] if argv is None else argv
    step = "--step" in argv
    args = [a for a in argv if a != "--step"]
    if len(args) != 2:
        print("usage: python -m fenicsx_fluid.solver CASE MESH_DIR [--step]", file=sys.stderr)
        return 2
    try:
        case = load(args[0])
        if step and not case.capsules:
            raise CaseError(f"{args[0]}: --step needs a [capsule] table")
        solver = FluidSolver(case, args[1])
    except (CaseError, MeshError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = {"ranks": MPI.COMM_WORLD.size, "single_phase_pressure_pa": solver.single_phase_pressure()}
    if step:
        from .point_sources import pre_stressed_half_ring

        rings = [pre_stressed_half_ring(c.centre_x, c.radius, c.pre_stress * c.thickness, c.points)
                 for c in case.capsules]
        x = np.vstack([r[0] for r in rings])
        f = np.vstack([r[1] for r in rings])
        solver.initialise()
        u, p_in = solver.solve_step(case.time.dt, x, f)
        out.update(step_inlet_pressure_pa=p_in, velocities=u.tolist())
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
