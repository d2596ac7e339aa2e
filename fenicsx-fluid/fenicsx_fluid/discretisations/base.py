"""The interface every discretisation (velocity–pressure pair) of the fluid solver offers.

A discretisation says which mixed element to use on the quadrilateral cell, which quadrature
to integrate with (docs/ARCHITECTURE.md: 4×4 Gauss points per cell, 4 per facet — dolfinx
``quadrature_degree = 6``, basix's Gauss–Jacobi rule of degree 6 has 4 points per direction),
whether the linear system of a time step is symmetric (Cholesky/LDLᵀ is then used), and any
stabilisation term it adds to the residual of the weak form assembled in
:mod:`fenicsx_fluid.solver`.

The solver's residual per step (BDF, see ``solver.py``) is, for all test functions (v, q),

    R = ρc₀/dt (u, v) − (h, v) + a_visc(u, v) + ρ((w·∇)u, v) − (p, ∇·v) − (q, ∇·u)
        − Σ_j F_j·v(X_j) + S(u, p; v, q)

with ``h`` the BDF history ``ρ(c₁uⁿ + c₂uⁿ⁻¹)/dt``, ``w`` the advecting velocity (absent
without convective inertia) and ``S`` the discretisation's stabilisation (zero for the
inf-sup stable pairs).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import ufl


@dataclass
class Terms:
    """What a stabilisation needs to form the strong momentum residual."""

    u: object
    p: object
    v: object
    q: object
    rho: object
    mu: object
    #: ``ρc₀/dt`` (a dolfinx Constant, zero for a steady solve).
    mass: object
    #: ``ρ(c₁uⁿ + c₂uⁿ⁻¹)/dt`` (UFL vector, or None for a steady solve).
    history: Optional[object]
    #: The advecting velocity w of the convective term, or None.
    advecting: Optional[object]
    #: ``σ_visc(u)``: ``μ∇u`` (gradient form) or ``2μD(u)`` (symmetric form).
    viscous_stress: Callable
    dx: object


@dataclass(frozen=True)
class Discretisation:
    """An inf-sup stable pair: no stabilisation."""

    name: str
    velocity_degree: int
    pressure_family: str
    pressure_degree: int
    quadrature_degree: int = 6
    stabilised: bool = False

    def velocity_element(self, cell):
        return ufl.VectorElement("Lagrange", cell, self.velocity_degree)

    def pressure_element(self, cell):
        return ufl.FiniteElement(self.pressure_family, cell, self.pressure_degree)

    def mixed_element(self, cell):
        return ufl.MixedElement([self.velocity_element(cell), self.pressure_element(cell)])

    def symmetric(self, convective: bool) -> bool:
        """The assembled step matrix is symmetric (with dolfinx's symmetric Dirichlet rows and
        columns): true without convection and without a non-symmetric stabilisation."""
        return not convective and not self.stabilised

    def stabilisation(self, t: Terms):
        """The term ``S(u, p; v, q)`` added to the residual (None: none)."""
        return None
