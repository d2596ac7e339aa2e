"""The registry of discretisations, by the names of the case file (``fluid.discretisation``).

Adding one is a new module here with a ``DISCRETISATION`` object (see :mod:`.base`) and one
line below; the solver and the server look names up here only.
"""

from . import q1_q1_gls, q2_p1disc, q2_q1, q3_q2
from .base import Discretisation, Terms

REGISTRY = {
    m.DISCRETISATION.name: m.DISCRETISATION for m in (q2_p1disc, q2_q1, q1_q1_gls, q3_q2)
}


def get(name: str) -> Discretisation:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"unknown discretisation {name!r}; expected one of {sorted(REGISTRY)}"
        ) from None


__all__ = ["REGISTRY", "get", "Discretisation", "Terms"]
