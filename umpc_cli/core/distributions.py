"""Disturbance distributions: what the design may use (moments) and how w is drawn.

Every distribution exposes ``mean`` and ``cov`` (``None`` where unknown) and draws
samples with an explicit ``numpy.random.Generator`` (no global RNG). ``Moments`` gives the
design only the first two moments (thesis ch. 4); simulation draws from ``sample_as``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import NumericalError


class Distribution(ABC):
    """A law of w on ℝⁿ."""

    @property
    @abstractmethod
    def dim(self) -> int:
        """Dimension n of w."""

    @property
    def mean(self) -> np.ndarray | None:
        return None

    @property
    def cov(self) -> np.ndarray | None:
        return None

    @abstractmethod
    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` i.i.d. draws, shape ``(size, n)``."""


@dataclass(frozen=True, eq=False)
class Gaussian(Distribution):
    """``N(mean, cov)``."""

    mu: np.ndarray
    sigma: np.ndarray

    @property
    def dim(self) -> int:
        return self.mu.size

    @property
    def mean(self) -> np.ndarray:
        return self.mu

    @property
    def cov(self) -> np.ndarray:
        return self.sigma

    @cached_property
    def _factor(self) -> np.ndarray:
        """``L`` with ``L Lᵀ = Σ`` (eigenvectors scaled): one eigh per law, not per draw."""
        w, V = np.linalg.eigh(self.sigma)
        return V * np.sqrt(np.maximum(w, 0.0))

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.mu + rng.standard_normal((size, self.dim)) @ self._factor.T


@dataclass(frozen=True, eq=False)
class TruncatedGaussian(Distribution):
    """``N(mean, cov)`` conditioned on ``w ∈ support`` (rejection sampling, capped).

    ``mean``/``cov`` are unknown here (``None``); the mean and covariance a design may use
    (exact on a box with a diagonal cov, else a safe bound) are those of
    :func:`umpc_cli.core.moments.design_moments`. ``base`` holds the untruncated law.
    """

    base: Gaussian
    support: ConvexSet
    max_tries: int = 1000

    @property
    def dim(self) -> int:
        return self.base.dim

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        out = np.empty((0, self.dim))
        for _ in range(self.max_tries):
            draw = self.base.sample(rng, max(2 * (size - len(out)), 16))
            out = np.vstack([out, draw[contains(self.support, draw)]])
            if len(out) >= size:
                return out[:size]
        raise NumericalError(
            f"truncated Gaussian: acceptance too low ({len(out)} of {size} after "
            f"{self.max_tries} rounds)"
        )


@dataclass(frozen=True, eq=False)
class UniformOnSet(Distribution):
    """Uniform on a bounded set: exact for boxes, balls, ellipsoids; rejection otherwise."""

    support: ConvexSet

    @property
    def dim(self) -> int:
        return self.support.dim

    @property
    def mean(self) -> np.ndarray | None:
        S = self.support
        if isinstance(S, Box):
            return 0.5 * (S.lower + S.upper)
        if isinstance(S, NormBall | Ellipsoid):
            return S.center
        return None

    @property
    def cov(self) -> np.ndarray | None:
        S = self.support
        n = S.dim
        if isinstance(S, Box):
            return np.diag((S.upper - S.lower) ** 2 / 12.0)
        if isinstance(S, NormBall) and S.p == 2:
            return np.eye(n) * S.radius**2 / (n + 2)
        if isinstance(S, Ellipsoid):
            return S.shape * S.radius**2 / (n + 2)
        return None

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return sample_uniform(self.support, rng, size)


@dataclass(frozen=True, eq=False)
class VerticesOf(Distribution):
    """Uniform over the vertices of a polytope (the worst case for robust checks)."""

    V: np.ndarray

    @property
    def dim(self) -> int:
        return self.V.shape[1]

    @property
    def mean(self) -> np.ndarray:
        return self.V.mean(axis=0)

    @property
    def cov(self) -> np.ndarray:
        return np.atleast_2d(np.cov(self.V.T, bias=True))

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.V[rng.integers(0, len(self.V), size)]


@dataclass(frozen=True, eq=False)
class Empirical(Distribution):
    """Rows of a samples file, drawn i.i.d. with replacement."""

    data: np.ndarray

    @property
    def dim(self) -> int:
        return self.data.shape[1]

    @property
    def mean(self) -> np.ndarray:
        return self.data.mean(axis=0)

    @property
    def cov(self) -> np.ndarray:
        return np.atleast_2d(np.cov(self.data.T))

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.data[rng.integers(0, len(self.data), size)]


@dataclass(frozen=True, eq=False)
class Moments(Distribution):
    """Only the first two moments are known to the design; ``sample_as`` draws in simulation."""

    mu: np.ndarray
    sigma: np.ndarray
    sample_as: Distribution

    @property
    def dim(self) -> int:
        return self.mu.size

    @property
    def mean(self) -> np.ndarray:
        return self.mu

    @property
    def cov(self) -> np.ndarray:
        return self.sigma

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.sample_as.sample(rng, size)


@dataclass(frozen=True, eq=False)
class LinearMap(Distribution):
    """The law of ``w = E d`` (``disturbance.input``): d drawn from ``inner``.

    ``mean = E μ_d``, ``cov = E Σ_d Eᵀ`` (singular when ``q < n``: never inverted here;
    the methods that need a confidence set build it on d, see ``inner``).
    """

    E: np.ndarray
    inner: Distribution

    @property
    def dim(self) -> int:
        return self.E.shape[0]

    @property
    def mean(self) -> np.ndarray | None:
        mu = self.inner.mean
        return None if mu is None else self.E @ mu

    @property
    def cov(self) -> np.ndarray | None:
        S = self.inner.cov
        return None if S is None else self.E @ S @ self.E.T

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.inner.sample(rng, size) @ self.E.T


def contains(S: ConvexSet, X: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Vectorized membership of rows of X in S (boxes, balls, ellipsoids, polytopes)."""
    X = np.atleast_2d(X)
    if isinstance(S, Box):
        return np.all((X >= S.lower - tol) & (X <= S.upper + tol), axis=1)
    if isinstance(S, NormBall):
        return np.linalg.norm(X - S.center, ord=S.p, axis=1) <= S.radius + tol
    if isinstance(S, Ellipsoid):
        D = X - S.center
        q = np.einsum("ki,ij,kj->k", D, np.linalg.pinv(S.shape), D)
        return q <= S.radius**2 + tol
    if isinstance(S, HPolytope):
        return S.contains(X, tol)
    if isinstance(S, VPolytope):
        return S.to_hpolytope().contains(X, tol)
    raise TypeError(f"membership not available for {type(S).__name__}")


def sample_uniform(S: ConvexSet, rng: np.random.Generator, size: int) -> np.ndarray:
    """Uniform samples on S: exact for boxes, p=2 balls and ellipsoids; else rejection."""
    n = S.dim
    if isinstance(S, Box):
        return S.lower + (S.upper - S.lower) * rng.random((size, n))
    if isinstance(S, NormBall | Ellipsoid) and (isinstance(S, Ellipsoid) or S.p == 2):
        g = rng.standard_normal((size, n))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        r = rng.random(size) ** (1.0 / n)
        U = g * r[:, None] * S.radius
        if isinstance(S, Ellipsoid):
            w, V = np.linalg.eigh(S.shape)
            U = U @ (V * np.sqrt(np.maximum(w, 0))).T
        return S.center + U
    if isinstance(S, NormBall) and np.isinf(S.p):
        return S.center + S.radius * (2 * rng.random((size, n)) - 1)
    # rejection from the bounding box
    E = np.vstack([np.eye(n), -np.eye(n)])
    h = S.support(E)
    lo, hi = -h[n:], h[:n]
    out = np.empty((0, n))
    for _ in range(10_000):
        draw = lo + (hi - lo) * rng.random((max(2 * (size - len(out)), 64), n))
        out = np.vstack([out, draw[contains(S, draw)]])
        if len(out) >= size:
            return out[:size]
    raise NumericalError("uniform sampling by rejection: acceptance too low")
