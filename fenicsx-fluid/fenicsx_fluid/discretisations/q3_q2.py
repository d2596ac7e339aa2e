"""Q3–Q2 Taylor–Hood: bicubic velocity, biquadratic continuous pressure (FEniCSx only).

Quadrature stays at 4×4 Gauss points per cell (degree 7 per direction): exact for the viscous
and pressure terms on affine cells, and for the Q3×Q3 mass term up to the degree-6 product
per direction (docs/ARCHITECTURE.md asks every cell integral to use 4×4 points).
"""

from .base import Discretisation

DISCRETISATION = Discretisation(
    name="q3-q2", velocity_degree=3, pressure_family="Lagrange", pressure_degree=2
)
