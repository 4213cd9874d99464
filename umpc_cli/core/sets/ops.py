"""Set operations by support functions: Pontryagin difference, inclusion, images."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.polytope import HPolytope


def pontryagin_difference(P: HPolytope, S: ConvexSet) -> HPolytope:
    """``P ⊖ S = {x : x + s ∈ P ∀ s ∈ S} = {x : a_iᵀx ≤ b_i − h(S, a_i)}``.

    The representation may be redundant or empty; callers check what they need.
    """
    return HPolytope(P.A, P.b - S.support(P.A))


def inclusion_margins(S: ConvexSet, P: HPolytope) -> np.ndarray:
    """``b_i − h(S, a_i)`` per row of P: all ≥ 0 iff ``S ⊆ P``."""
    return P.b - S.support(P.A)


def is_subset(S: ConvexSet, P: HPolytope, tol: float = 1e-9) -> bool:
    """``S ⊆ P`` by support functions (one support query per row of P)."""
    return bool(np.all(inclusion_margins(S, P) >= -tol))


def preimage(P: HPolytope, M: np.ndarray) -> HPolytope:
    """``{x : M x ∈ P}``."""
    return HPolytope(P.A @ M, P.b)


def intersect(*polys: HPolytope) -> HPolytope:
    """Intersection, by stacking rows (possibly redundant)."""
    return HPolytope(np.vstack([p.A for p in polys]), np.concatenate([p.b for p in polys]))


def scale(P: HPolytope, alpha: float) -> HPolytope:
    """``α P`` for ``α > 0``."""
    return HPolytope(P.A, alpha * P.b)
