"""Q1–Q1 equal order with PSPG (pressure-stabilising Petrov–Galerkin, the pressure part of
GLS) stabilisation (FEniCSx only).

Equal-order pairs violate the inf-sup condition; PSPG adds to the residual the strong momentum
residual tested with the pressure gradient,

    S = −Σ_K τ_K (r(u, p), ∇q)_K,
    r(u, p) = ρc₀/dt u − h + ρ(w·∇)u − ∇·σ_visc(u) + ∇p,

so the continuity row reads ``−(q, ∇·u) − τ(∇p, ∇q) − …``: a negative semi-definite pressure
block that keeps the saddle point solvable, and the term vanishes for the exact solution
(consistency). ``τ_K = α (ρc₀/dt + 2ρ|w|/h_K + 4μ/h_K²)⁻¹`` (Tezduyar's time-scale form) with
``α = 1/3`` and ``h_K`` the cell diameter. ``∇·σ_visc`` of a bilinear field is not zero on
non-affine cells and is kept.

Limitation: the point forces of the membrane are not in ``r`` (they would add
``τ F_j·∇q(X_j)`` to the pressure rows): the stabilisation is consistent away from the
membrane only, and spreading/sampling stay adjoint on the velocity rows. The matrix is not
symmetric (the ``ρc₀/dt u`` and ``∇·σ`` parts of ``r``), so LU is used.
"""

from dataclasses import dataclass

import ufl

from .base import Discretisation, Terms

ALPHA = 1.0 / 3.0


@dataclass(frozen=True)
class PspgDiscretisation(Discretisation):
    stabilised: bool = True

    def stabilisation(self, t: Terms):
        msh = t.u.ufl_domain()
        h = ufl.CellDiameter(msh)
        inv_tau = t.mass + 4.0 * t.mu / h**2
        r = t.mass * t.u - ufl.div(t.viscous_stress(t.u)) + ufl.grad(t.p)
        if t.history is not None:
            r = r - t.history
        if t.advecting is not None:
            w = t.advecting
            inv_tau = inv_tau + 2.0 * t.rho * ufl.sqrt(ufl.dot(w, w) + 1e-300) / h
            r = r + t.rho * ufl.dot(ufl.grad(t.u), w)
        tau = ALPHA / inv_tau
        return -tau * ufl.inner(r, ufl.grad(t.q)) * t.dx


DISCRETISATION = PspgDiscretisation(
    name="q1-q1-gls", velocity_degree=1, pressure_family="Lagrange", pressure_degree=1
)
