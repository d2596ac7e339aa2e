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

The point forces of the membrane are part of ``h``'s side of the strong residual too
(``r − Σ_j F_j δ(x − X_j)``), so the consistent term adds ``τ(X_j) F_j·∇q(X_j)`` to the
residual, i.e. ``−τ_j F_j·∇ψ_k(X_j)`` to the pressure rows of the right-hand side
(:meth:`PspgDiscretisation.point_force_weights`, spread by
:meth:`fenicsx_fluid.point_sources.PointSources.spread_to_pressure`), with ``τ_j`` of the
point's cell and the advecting velocity sampled at the point. Without it a pressurised capsule
at rest loses 4 % of its Laplace jump (the test ``…capsule_at_rest_has_the_laplace_jump``).
Spreading and sampling stay adjoint on the velocity rows. The matrix is not symmetric (the
``ρc₀/dt u`` and ``∇·σ`` parts of ``r``), so LU is used.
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

    def point_force_weights(self, mass, mu, rho, diameter, speed):
        """``−τ_j`` at the membrane points (numpy): ``mass`` = ρc₀/dt (0 when steady), ``mu``,
        ``rho`` in the solver's units, the cells' ``diameter`` and the advecting ``speed``
        |w(X_j)| (zeros without convection), both (n,)."""
        inv_tau = mass + 4.0 * mu / diameter**2 + 2.0 * rho * speed / diameter
        return -ALPHA / inv_tau


DISCRETISATION = PspgDiscretisation(
    name="q1-q1-gls", velocity_degree=1, pressure_family="Lagrange", pressure_degree=1
)
