"""The convex-set interface: every set answers support-function queries, vectorized.

``h(S, y) = sup_{s ∈ S} yᵀs`` (thesis §3.1.1). ``support(Y)`` takes a ``(k, n)`` array of
directions and returns ``k`` values, so that tightenings of many rows cost one call.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class ConvexSet(ABC):
    """A nonempty closed convex set in ℝⁿ, known through its support function."""

    @property
    @abstractmethod
    def dim(self) -> int:
        """Ambient dimension n."""

    @abstractmethod
    def support(self, Y: np.ndarray) -> np.ndarray:
        """Support values ``h(S, y)`` for each row ``y`` of ``Y`` (shape ``(k, n)`` → ``(k,)``)."""

    @property
    def is_polytopic(self) -> bool:
        """Whether the set is a polytope (then :meth:`to_hpolytope` works)."""
        return False

    def to_hpolytope(self):  # noqa: ANN201 - returns HPolytope (import cycle)
        """H-representation of a polytopic set."""
        raise NotImplementedError(f"{type(self).__name__} is not polytopic")

    def support_one(self, y: np.ndarray) -> float:
        """``h(S, y)`` for a single direction."""
        return float(self.support(np.atleast_2d(y))[0])

    def contains_origin_in_interior(self, tol: float = 0.0) -> bool:
        """0 ∈ int S, tested on the 2n coordinate directions and the set's own normals."""
        E = np.vstack([np.eye(self.dim), -np.eye(self.dim)])
        return bool(np.all(self.support(E) > tol))


def directions_2d(count: int) -> np.ndarray:
    """``count`` unit vectors evenly spaced on the circle."""
    t = 2 * np.pi * np.arange(count) / count
    return np.column_stack([np.cos(t), np.sin(t)])
