"""Flat disturbance sets ``W = E D`` (``disturbance.input``) and the ε-outer minimal RPI set.

Raković et al.'s contraction ``A_Kˢ W ⊆ α W`` needs ``0 ∈ int W``; for a flat W it fails
for every s (``A_Kˢ W`` leaves the span of E). The minimal RPI set is then approximated
through a full-dimensional cover ``W ⊆ W⁺ ⊆ E·D ⊕ δ B∞`` (:func:`cover`):

* ``F⁺ = F(α, s)`` computed for ``W⁺`` is RPI for ``W⁺``, hence for ``W ⊆ W⁺``, and
  contains ``X_O(W⁺) ⊇ X_O(W)``: an outer approximation, on the safe side;
* ``X_O(W⁺) ⊆ X_O(W) ⊕ δ X_O(B∞)`` (Minkowski sums commute with linear maps), so
  ``F⁺ ⊆ X_O(W) ⊕ B∞(ε⁺ + δ M_B)`` with ``M_B ≥ max_j h(X_O(B∞), ±e_j)`` read off an
  outer mRPI set of the unit box; δ is chosen so that ``δ M_B = ε/2`` and ``ε⁺ ≤ ε/2``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, LinearImage, NormBall, VPolytope
from umpc_cli.core.sets.invariant import MRPIResult, mrpi_outer
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import AssumptionError


@dataclass(frozen=True, eq=False)
class Zonotope(ConvexSet):
    """``{c + G s : ‖s‖∞ ≤ 1}``; ``h(Z, y) = yᵀc + Σ_j |yᵀg_j|``."""

    center: np.ndarray
    G: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float).ravel())
        object.__setattr__(self, "G", np.atleast_2d(np.asarray(self.G, dtype=float)))

    @property
    def dim(self) -> int:
        return self.center.size

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = np.asarray(Y, dtype=float).reshape(-1, self.dim)
        return Y @ self.center + np.abs(Y @ self.G).sum(axis=1)

    @property
    def is_polytopic(self) -> bool:
        return True

    def to_hpolytope(self) -> HPolytope:
        """Facets of a full-dimensional zonotope: for each rank-(n−1) set of generators,
        the normal a orthogonal to them and ``±aᵀx ≤ ±aᵀc + Σ_j |aᵀg_j|``."""
        n, p = self.G.shape
        if n == 1:
            normals = np.array([[1.0]])
        else:
            rows = []
            for idx in itertools.combinations(range(p), n - 1):
                U, s, _ = np.linalg.svd(self.G[:, idx], full_matrices=True)
                if s[-1] > 1e-12 * max(1.0, s[0]):
                    rows.append(U[:, -1])
            normals = np.unique(np.round(_canonical(np.array(rows)), 12), axis=0)
        A = np.vstack([normals, -normals])
        return HPolytope(A, self.support(A))

    def vertices(self) -> np.ndarray:
        """The extreme points (rows), from all ``2^p`` sign patterns."""
        from scipy.spatial import ConvexHull

        S = np.array(list(itertools.product([-1.0, 1.0], repeat=self.G.shape[1])))
        V = self.center + S @ self.G.T
        if self.dim == 1:
            return np.array([[V.min()], [V.max()]])
        return V[ConvexHull(V).vertices]


def _canonical(N: np.ndarray) -> np.ndarray:
    """Unit rows with the sign fixed (first nonzero entry positive), for deduplication."""
    N = N / np.linalg.norm(N, axis=1, keepdims=True)
    first = np.argmax(np.abs(N) > 1e-12, axis=1)
    sign = np.sign(N[np.arange(len(N)), first])
    return N * sign[:, None]


def is_flat(W: ConvexSet) -> bool:
    """W is a disturbance-input image ``E D`` with ``rank E < n`` (no interior at all; the
    ±eᵢ support test of :meth:`ConvexSet.contains_origin_in_interior` cannot see this)."""
    return isinstance(W, LinearImage) and int(np.linalg.matrix_rank(W.M)) < W.dim


def cover(W: LinearImage, delta: float) -> ConvexSet:
    """A full-dimensional ``W⁺`` with ``W ⊆ W⁺ ⊆ W ⊕ δ B∞`` that :func:`mrpi_outer` knows.

    * D a box: the zonotope ``E·D ⊕ δ B∞`` (generators ``E diag(r)`` and ``δ I``);
    * D an ellipsoid ``E(M, c, ρ)`` (or a 2-norm ball): ``E(EMEᵀ + (δ/ρ)² I, Ec, ρ)``, since
      ``√(yᵀ(S + η I)y) ≤ √(yᵀSy) + √η ‖y‖₂`` and ``B₂ ⊆ B∞``;
    * D another polytope: ``conv(E vert D) ⊕ δ B∞`` by its vertex sums.
    """
    E, D = W.M, W.inner
    n = W.dim
    if isinstance(D, Box):
        c, r = 0.5 * (D.lower + D.upper), 0.5 * (D.upper - D.lower)
        return Zonotope(E @ c, np.hstack([E * r[None, :], delta * np.eye(n)]))
    if isinstance(D, NormBall) and D.p == 2:
        D = Ellipsoid(np.eye(D.dim), D.center, D.radius)
    if isinstance(D, Ellipsoid):
        S = E @ D.shape @ E.T + (delta / D.radius) ** 2 * np.eye(n)
        return Ellipsoid(S, E @ D.center, D.radius)
    if D.is_polytopic:
        V = D.vertices() if hasattr(D, "vertices") else D.to_hpolytope().vertices()
        from scipy.spatial import ConvexHull

        B = Box(-delta * np.ones(n), delta * np.ones(n)).vertices()
        pts = ((V @ E.T)[:, None, :] + B[None, :, :]).reshape(-1, n)
        return VPolytope(pts[ConvexHull(pts).vertices] if n > 1 else pts)
    raise AssumptionError(f"a flat W = E D needs D polytopic, a 2-norm ball or an ellipsoid, "
                          f"not a {type(D).__name__}", check="W supported by mRPI")


def full_dimensional_image(W: LinearImage) -> ConvexSet | None:
    """``E D`` for E of full row rank as a set :func:`mrpi_outer` knows: an ellipsoid
    ``E(E M Eᵀ, E c, r)`` or a V-polytope ``conv(E vert D)``; ``None`` if not available."""
    E, D = W.M, W.inner
    if isinstance(D, Ellipsoid):
        return Ellipsoid(E @ D.shape @ E.T, E @ D.center, D.radius)
    if isinstance(D, NormBall) and D.p == 2:
        return Ellipsoid(E @ E.T, E @ D.center, D.radius)
    if D.is_polytopic and hasattr(D, "vertices"):
        return VPolytope(D.vertices() @ E.T)
    if D.is_polytopic:
        return VPolytope(D.to_hpolytope().vertices() @ E.T)
    return None


def mrpi_outer_relint(A_K: np.ndarray, W: ConvexSet, epsilon: float) -> MRPIResult:
    """ε-outer minimal RPI set for any W with ``0 ∈ relint W``: :func:`mrpi_outer` when
    ``0 ∈ int W``, else through the cover ``W⁺`` of the module docstring.

    The result's ``epsilon`` is the Hausdorff (∞-norm) bound relative to ``X_O(W)``,
    ``ε⁺ + δ M_B ≤ ε``.

    Raises
    ------
    AssumptionError
        If W is neither full-dimensional with 0 inside nor a disturbance-input image.
    """
    if not is_flat(W):
        full = full_dimensional_image(W) if isinstance(W, LinearImage) else None
        return mrpi_outer(A_K, W if full is None else full, epsilon)
    n = A_K.shape[0]
    unit = mrpi_outer(A_K, Box(-np.ones(n), np.ones(n)), 0.1)
    M_B = float(unit.set.support(np.vstack([np.eye(n), -np.eye(n)])).max())
    delta = 0.5 * epsilon / M_B
    W_plus = cover(W, delta)
    if not W_plus.contains_origin_in_interior():
        raise AssumptionError("W = E D must contain the origin", check="0 ∈ relint W")
    res = mrpi_outer(A_K, W_plus, 0.5 * epsilon)
    return replace(res, epsilon=res.epsilon + delta * M_B, requested=epsilon)
