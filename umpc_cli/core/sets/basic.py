"""Sets with closed-form support functions: boxes, p-norm balls, ellipsoids, V-polytopes,
linear images and Minkowski sums (thesis Remark 3.2, (3.21)–(3.22))."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from umpc_cli.core.sets.base import ConvexSet


def _row_vectors(Y: np.ndarray, n: int) -> np.ndarray:
    Y = np.asarray(Y, dtype=float)
    return Y.reshape(-1, n)


@dataclass(frozen=True, eq=False)
class Box(ConvexSet):
    """``{x : lower ≤ x ≤ upper}``; ``h(B, y) = Σ max(yᵢ lᵢ, yᵢ uᵢ)``."""

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", np.asarray(self.lower, dtype=float).ravel())
        object.__setattr__(self, "upper", np.asarray(self.upper, dtype=float).ravel())

    @property
    def dim(self) -> int:
        return self.lower.size

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        return np.maximum(Y * self.lower, Y * self.upper).sum(axis=1)

    @property
    def is_polytopic(self) -> bool:
        return True

    def to_hpolytope(self):  # noqa: ANN201
        from umpc_cli.core.sets.polytope import HPolytope

        n = self.dim
        return HPolytope(np.vstack([np.eye(n), -np.eye(n)]),
                         np.concatenate([self.upper, -self.lower]))

    def vertices(self) -> np.ndarray:
        """All 2ⁿ corners (rows)."""
        corners = itertools.product(*zip(self.lower, self.upper, strict=True))
        return np.unique(np.array(list(corners), dtype=float), axis=0)


@dataclass(frozen=True, eq=False)
class NormBall(ConvexSet):
    """``{x : ‖x − c‖_p ≤ r}``; ``h = yᵀc + r‖y‖_q`` with ``1/p + 1/q = 1`` (Remark 3.2)."""

    p: float
    radius: float
    center: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float).ravel())
        object.__setattr__(self, "p", float(self.p))

    @property
    def dim(self) -> int:
        return self.center.size

    @property
    def dual_norm(self) -> float:
        """The exponent q of the dual norm."""
        if self.p == 1:
            return np.inf
        if np.isinf(self.p):
            return 1.0
        return self.p / (self.p - 1.0)

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        return Y @ self.center + self.radius * np.linalg.norm(Y, ord=self.dual_norm, axis=1)

    @property
    def is_polytopic(self) -> bool:
        return self.p == 1 or np.isinf(self.p)

    def to_hpolytope(self):  # noqa: ANN201
        from umpc_cli.core.sets.polytope import HPolytope

        n, r, c = self.dim, self.radius, self.center
        if np.isinf(self.p):
            return Box(c - r, c + r).to_hpolytope()
        if self.p == 1:
            S = np.array(list(itertools.product([-1.0, 1.0], repeat=n)))
            return HPolytope(S, r + S @ c)
        return super().to_hpolytope()

    def vertices(self) -> np.ndarray:
        n, r, c = self.dim, self.radius, self.center
        if np.isinf(self.p):
            return Box(c - r, c + r).vertices()
        if self.p == 1:
            return np.vstack([c + r * np.eye(n), c - r * np.eye(n)])
        raise NotImplementedError("a 2-norm ball has no vertices")


@dataclass(frozen=True, eq=False)
class Ellipsoid(ConvexSet):
    """``E(M, c, r) = {x : (x − c)ᵀ M⁻¹ (x − c) ≤ r²}``; ``h = yᵀc + r √(yᵀMy)`` (Remark 3.2).

    Note the thesis's chapter 4 writes the level as ``r`` (not ``r²``): ``E(M, c, ρ)`` there
    is ``Ellipsoid(M, c, radius=√ρ)`` here.
    """

    shape: np.ndarray
    center: np.ndarray
    radius: float = 1.0

    def __post_init__(self) -> None:
        M = np.atleast_2d(np.asarray(self.shape, dtype=float))
        object.__setattr__(self, "shape", M)
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float).ravel())

    @property
    def dim(self) -> int:
        return self.center.size

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        quad = np.einsum("ki,ij,kj->k", Y, self.shape, Y)
        return Y @ self.center + self.radius * np.sqrt(np.maximum(quad, 0.0))


@dataclass(frozen=True, eq=False)
class VPolytope(ConvexSet):
    """``conv{v₁, …, v_k}``; ``h = maxᵢ yᵀvᵢ`` (Remark 3.2)."""

    V: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "V", np.atleast_2d(np.asarray(self.V, dtype=float)))

    @property
    def dim(self) -> int:
        return self.V.shape[1]

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        return (Y @ self.V.T).max(axis=1)

    @property
    def is_polytopic(self) -> bool:
        return True

    def vertices(self) -> np.ndarray:
        return self.V

    def to_hpolytope(self):  # noqa: ANN201
        from umpc_cli.core.sets.polytope import hull_to_hpolytope

        return hull_to_hpolytope(self.V)


@dataclass(frozen=True, eq=False)
class LinearImage(ConvexSet):
    """``M S``; ``h(MS, y) = h(S, Mᵀy)`` (3.22)."""

    M: np.ndarray
    inner: ConvexSet

    def __post_init__(self) -> None:
        object.__setattr__(self, "M", np.atleast_2d(np.asarray(self.M, dtype=float)))

    @property
    def dim(self) -> int:
        return self.M.shape[0]

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        return self.inner.support(Y @ self.M)


@dataclass(frozen=True, eq=False)
class MinkowskiSum(ConvexSet):
    """``S₁ ⊕ … ⊕ S_k`` kept implicit; ``h = Σ h(Sᵢ, y)`` (3.21). ``scale`` multiplies it."""

    terms: tuple[ConvexSet, ...]
    scale: float = 1.0
    _dim: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        dims = {t.dim for t in self.terms}
        if len(dims) != 1:
            raise ValueError(f"Minkowski sum of sets of different dimensions {sorted(dims)}")
        object.__setattr__(self, "_dim", dims.pop())

    @property
    def dim(self) -> int:
        return self._dim

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = _row_vectors(Y, self.dim)
        return self.scale * sum(t.support(Y) for t in self.terms)


def reachable_set(A_K: np.ndarray, W: ConvexSet, k: int) -> MinkowskiSum | None:
    """``S̃_k = ⊕_{j<k} A_Kʲ W`` (3.11), implicit; ``None`` for ``S̃_0 = {0}``."""
    if k == 0:
        return None
    powers = [np.linalg.matrix_power(A_K, j) for j in range(k)]
    return MinkowskiSum(tuple(LinearImage(P, W) for P in powers))
