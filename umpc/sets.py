"""The set library of umpc as a public API: convex sets known by their support function,
polytopes in H- and V-representation, and invariant sets with their certificates.

Every class wraps the core set of :mod:`umpc_cli.core.sets` (``.core``); operations keep
sets implicit where that is exact and cheap (Minkowski sums and linear images by support
functions, thesis (3.21)–(3.22)) and give explicit polytopes on request.

>>> from umpc.sets import Box, Polytope, max_rpi
>>> X = Box([-1, -1], [1, 1])
>>> W = Box([-0.1, -0.1], [0.1, 0.1])
>>> S = (X + W).to_polytope()                 # explicit Minkowski sum
>>> round(S.volume(), 6)
4.84
>>> round((X - W).volume(), 6)                # Pontryagin difference X ⊖ W
3.24
>>> r = max_rpi([[0.5, 0.2], [0.0, 0.6]], X, W)
>>> r.certificate.ok, r.epsilon
(True, 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from umpc._guard import public, public_class
from umpc_cli.core.sets import basic as _b
from umpc_cli.core.sets import invariant as _inv
from umpc_cli.core.sets import ops as _ops
from umpc_cli.core.sets.base import ConvexSet as _CoreSet
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope, remove_redundancy
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES
from umpc_cli.errors import BadInputError

__all__ = [
    "Ball",
    "Box",
    "ConvexSet",
    "Ellipsoid",
    "InvariantSet",
    "Polytope",
    "RPICertificate",
    "certify_rpi",
    "max_pi",
    "max_rpi",
    "mrpi_outer",
]

ArrayLike = Any  # numpy array or nested sequences of numbers


def _matrix(M: ArrayLike, name: str) -> np.ndarray:
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if A.ndim != 2 or not np.all(np.isfinite(A)):
        raise BadInputError(f"{name}: expected a finite 2-D matrix, got shape {A.shape}")
    return A


def _vector(v: ArrayLike, name: str, size: int | None = None) -> np.ndarray:
    x = np.asarray(v, dtype=float).ravel()
    if size is not None and x.size != size:
        raise BadInputError(f"{name}: expected {size} entries, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise BadInputError(f"{name}: entries must be finite")
    return x


def _vertices(S: _CoreSet) -> np.ndarray:
    """Vertices (rows, possibly with non-extreme points) of a polytopic core set, including
    implicit sums and linear images of polytopes."""
    if isinstance(S, _b.MinkowskiSum):
        V = np.zeros((1, S.dim))
        for t in S.terms:
            Vt = _vertices(t)
            V = (V[:, None, :] + Vt[None, :, :]).reshape(-1, S.dim)
            V = V[_inv._hull_vertex_indices(V)] if V.shape[0] > S.dim + 1 else V
        return V * S.scale
    if isinstance(S, _b.LinearImage):
        return _vertices(S.inner) @ S.M.T
    if hasattr(S, "vertices") and S.is_polytopic:
        return np.atleast_2d(S.vertices())
    raise BadInputError(f"a {type(S).__name__} is not polytopic: it has no vertices "
                        "(use outer_polytope(directions))")


def _polytopic(S: _CoreSet) -> bool:
    if isinstance(S, _b.MinkowskiSum):
        return all(_polytopic(t) for t in S.terms)
    if isinstance(S, _b.LinearImage):
        return _polytopic(S.inner)
    return S.is_polytopic


@public_class
class ConvexSet:
    """A nonempty closed convex set in ℝⁿ, known through its support function
    ``h(S, y) = sup_{s∈S} yᵀs`` (thesis §3.1.1)."""

    def __init__(self, core: _CoreSet) -> None:
        self.core = core

    @property
    def dim(self) -> int:
        """Ambient dimension n."""
        return self.core.dim

    def support(self, Y: ArrayLike) -> np.ndarray | float:
        """``h(S, y)`` for each row of ``Y`` ``(k, n)``; a float for one direction ``(n,)``."""
        Y = np.asarray(Y, dtype=float)
        vals = self.core.support(Y.reshape(-1, self.dim))
        return float(vals[0]) if Y.ndim == 1 else vals

    def contains(self, X: ArrayLike, tol: float = 1e-9) -> np.ndarray | bool:
        """Membership of a point ``(n,)`` or of each row of ``X``, with slack ``tol``."""
        return self._contains(np.asarray(X, dtype=float), tol)

    def _contains(self, X: np.ndarray, tol: float) -> np.ndarray | bool:
        if _polytopic(self.core):
            return self.to_polytope().contains(X, tol)
        raise BadInputError(f"membership in an implicit {type(self.core).__name__} is not "
                            "available; use outer_polytope(directions) for a safe test")

    def affine_map(self, M: ArrayLike, c: ArrayLike | None = None) -> ConvexSet:
        """``M S + c`` (implicit, exact: ``h(MS + c, y) = h(S, Mᵀy) + yᵀc``, (3.22))."""
        M = _matrix(M, "M")
        if M.shape[1] != self.dim:
            raise BadInputError(f"M: expected {self.dim} columns, got {M.shape[1]}")
        img: _CoreSet = _b.LinearImage(M, self.core)
        if c is not None:
            img = _b.MinkowskiSum((img, _b.VPolytope(_vector(c, "c", M.shape[0])[None, :])))
        return ConvexSet(img)

    def minkowski_sum(self, other: ConvexSet, explicit: bool = False) -> ConvexSet:
        """``S ⊕ T``: implicit by support functions (3.21), or an explicit
        :class:`Polytope` (``explicit=True``, polytopic sets only)."""
        if other.dim != self.dim:
            raise BadInputError(f"Minkowski sum of sets of dimensions {self.dim} and {other.dim}")
        s = ConvexSet(_b.MinkowskiSum((self.core, other.core)))
        return s.to_polytope() if explicit else s

    def __add__(self, other: ConvexSet) -> ConvexSet:
        return self.minkowski_sum(other)

    def scaled(self, alpha: float) -> ConvexSet:
        """``α S`` for ``α ≥ 0``."""
        return ConvexSet(_b.MinkowskiSum((self.core,), scale=float(alpha)))

    @property
    def is_polytopic(self) -> bool:
        """Whether the set is a polytope (then :meth:`to_polytope` is exact)."""
        return _polytopic(self.core)

    def to_polytope(self) -> Polytope:
        """The exact H-representation of a polytopic set (vertex sums and Qhull for
        implicit sums; meant for low dimension)."""
        if isinstance(self.core, HPolytope | _b.Box | _b.VPolytope) or (
                isinstance(self.core, _b.NormBall) and self.core.is_polytopic):
            return Polytope._wrap(self.core.to_hpolytope())
        return Polytope._wrap(hull_to_hpolytope(_vertices(self.core)))

    def outer_polytope(self, directions: ArrayLike) -> Polytope:
        """``{x : Dx ≤ h(S, D)}``: the outer approximation on the rows of ``directions``
        (exact for a polytope when they include its facet normals)."""
        D = _matrix(directions, "directions")
        return Polytope(D, self.core.support(D))

    def plot(self, ax: Any, directions: int = 256, **style: Any) -> Any:  # noqa: ANN401
        """Draw a 2-D set on a matplotlib ``ax`` (filled polygon); returns the patch.
        Non-polytopic sets are drawn by their outer polygon on ``directions`` normals."""
        if self.dim != 2:
            raise BadInputError(f"plot: only 2-D sets, this one has dimension {self.dim}")
        from matplotlib.patches import Polygon as _Patch

        P = self.to_polytope() if self.is_polytopic else self.outer_polytope(
            _b_directions(directions))
        V = P.vertices()
        c = V.mean(axis=0)
        V = V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]
        style = {"alpha": 0.4, **style}
        patch = _Patch(V, closed=True, **style)
        ax.add_patch(patch)
        ax.update_datalim(V)
        ax.autoscale_view()
        return patch

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim}, core={type(self.core).__name__})"


def _b_directions(count: int) -> np.ndarray:
    from umpc_cli.core.sets.base import directions_2d

    return directions_2d(count)


@public_class
class Polytope(ConvexSet):
    """``{x : A x ≤ b}`` (H-representation); :meth:`from_vertices` builds ``conv V``.

    >>> P = Polytope([[-1, 0], [0, -1], [1, 1], [1, 1]], [0, 0, 1, 5])
    >>> P.minimal().A.shape                   # the row x₁ + x₂ ≤ 5 is redundant
    (3, 2)
    >>> round(P.volume(), 6), bool(P.contains([0.2, 0.2]))
    (0.5, True)
    """

    def __init__(self, A: ArrayLike, b: ArrayLike) -> None:
        A = _matrix(A, "A")
        b = np.asarray(b, dtype=float).ravel()
        if b.size != A.shape[0] or np.any(np.isnan(b)):
            raise BadInputError(f"b: expected {A.shape[0]} numbers (one per row of A), "
                                f"got {b.size}")
        super().__init__(HPolytope(A, b))

    @classmethod
    def _wrap(cls, core: _CoreSet) -> Polytope:
        obj = cls.__new__(cls)
        ConvexSet.__init__(obj, core)
        return obj

    @classmethod
    def from_vertices(cls, V: ArrayLike) -> Polytope:
        """``conv{v₁, …, v_k}`` (V-representation; rows of ``V``)."""
        return cls._wrap(_b.VPolytope(_matrix(V, "V")))

    @property
    def H(self) -> HPolytope:  # noqa: N802
        """The core H-polytope (converted from vertices once, by Qhull, if needed)."""
        if not isinstance(self.core, HPolytope):
            self.core = self.core.to_hpolytope()
        return self.core

    @property
    def A(self) -> np.ndarray:  # noqa: N802
        """Rows of ``A x ≤ b``."""
        return self.H.A

    @property
    def b(self) -> np.ndarray:
        """Right-hand sides of ``A x ≤ b``."""
        return self.H.b

    def vertices(self) -> np.ndarray:
        """Vertices (rows); low dimension."""
        if isinstance(self.core, _b.VPolytope):
            return self.core.V[_inv._hull_vertex_indices(self.core.V)] if self.dim > 1 \
                else np.array([[self.core.V.min()], [self.core.V.max()]])
        return self.H.vertices()

    def _contains(self, X: np.ndarray, tol: float) -> np.ndarray | bool:
        out = self.H.contains(X, tol)
        return bool(out) if np.ndim(out) == 0 else out

    def volume(self) -> float:
        """Lebesgue measure (area for n = 2) from the vertices; low dimension."""
        return self.H.volume()

    def minimal(self) -> Polytope:
        """Irredundant H-representation (one LP per row)."""
        return Polytope._wrap(remove_redundancy(self.H))

    def intersect(self, other: Polytope) -> Polytope:
        """``P ∩ Q`` (rows stacked; call :meth:`minimal` to drop redundant ones)."""
        return Polytope._wrap(_ops.intersect(self.H, other.H))

    def __and__(self, other: Polytope) -> Polytope:
        return self.intersect(other)

    def pontryagin_difference(self, S: ConvexSet) -> Polytope:
        """``P ⊖ S = {x : x + S ⊆ P} = {x : a_iᵀx ≤ b_i − h(S, a_i)}`` (exact)."""
        return Polytope._wrap(_ops.pontryagin_difference(self.H, S.core))

    def __sub__(self, S: ConvexSet) -> Polytope:
        return self.pontryagin_difference(S)

    def affine_map(self, M: ArrayLike, c: ArrayLike | None = None) -> ConvexSet:
        """``M P + c``: an explicit polytope for invertible square M (``{y : A M⁻¹(y − c)
        ≤ b}``), the implicit image otherwise."""
        M = _matrix(M, "M")
        if M.shape == (self.dim, self.dim) and np.linalg.cond(M) < 1e12:
            c = np.zeros(self.dim) if c is None else _vector(c, "c", self.dim)
            Ai = self.A @ np.linalg.inv(M)
            return Polytope._wrap(HPolytope(Ai, self.b + Ai @ c))
        return super().affine_map(M, c)

    def preimage(self, M: ArrayLike) -> Polytope:
        """``{x : M x ∈ P}``."""
        return Polytope._wrap(_ops.preimage(self.H, _matrix(M, "M")))

    def is_empty(self) -> bool:
        """Whether the polytope has no point (one LP)."""
        return self.H.is_empty()

    def is_subset_of(self, other: Polytope, tol: float = 1e-9) -> bool:
        """``P ⊆ Q`` by support functions (one LP per row of Q), up to ``tol``: True when
        every ``b_i − h(P, a_i) ≥ −tol``, so with the default a P up to 1e-9 outside Q (in
        Q's row units) counts as inside. ``tol=0`` is the strict test (a shared face may
        then fail on rounding); ``min(Q.b − P.support(Q.A))`` is the margin itself."""
        return _ops.is_subset(self.core, other.H, tol)

    def chebyshev_ball(self) -> tuple[np.ndarray, float]:
        """Center and radius of the largest inscribed 2-norm ball."""
        return self.H.chebyshev_ball()

    def __repr__(self) -> str:
        if isinstance(self.core, _b.VPolytope):
            return f"Polytope(dim={self.dim}, vertices={self.core.V.shape[0]})"
        return f"Polytope(dim={self.dim}, rows={self.core.A.shape[0]})"


@public_class
class Box(Polytope):
    """``{x : lower ≤ x ≤ upper}``."""

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        lo, up = _vector(lower, "lower"), _vector(upper, "upper", np.size(lower))
        if np.any(lo > up):
            raise BadInputError("Box: lower must be ≤ upper in every coordinate")
        ConvexSet.__init__(self, _b.Box(lo, up))

    def _contains(self, X: np.ndarray, tol: float) -> np.ndarray | bool:
        out = np.all((X >= self.core.lower - tol) & (X <= self.core.upper + tol), axis=-1)
        return bool(out) if np.ndim(out) == 0 else out

    def vertices(self) -> np.ndarray:
        return self.core.vertices()

    def volume(self) -> float:
        return float(np.prod(self.core.upper - self.core.lower))


@public_class
class Ball(ConvexSet):
    """``{x : ‖x − c‖_p ≤ r}`` for ``norm`` p ∈ {1, 2, inf} (1 and inf are polytopes)."""

    def __init__(self, radius: float, center: ArrayLike | None = None, *,
                 norm: float = 2, dim: int | None = None) -> None:
        if center is None:
            if dim is None:
                raise BadInputError("Ball: give center or dim")
            center = np.zeros(dim)
        if norm not in (1, 2, np.inf) or not radius >= 0:
            raise BadInputError("Ball: norm must be 1, 2 or inf and radius ≥ 0")
        super().__init__(_b.NormBall(float(norm), float(radius), _vector(center, "center")))

    def _contains(self, X: np.ndarray, tol: float) -> np.ndarray | bool:
        c = self.core
        d = np.linalg.norm(X - c.center, ord=c.p, axis=-1)
        out = d <= c.radius + tol
        return bool(out) if np.ndim(out) == 0 else out


@public_class
class Ellipsoid(ConvexSet):
    """``{x : (x − c)ᵀ M⁻¹ (x − c) ≤ r²}`` with ``shape`` M ≻ 0 (Remark 3.2)."""

    def __init__(self, shape: ArrayLike, center: ArrayLike | None = None,
                 radius: float = 1.0) -> None:
        M = _matrix(shape, "shape")
        if M.shape[0] != M.shape[1] or np.linalg.eigvalsh(0.5 * (M + M.T)).min() <= 0:
            raise BadInputError("Ellipsoid: shape must be symmetric positive definite")
        c = np.zeros(M.shape[0]) if center is None else _vector(center, "center", M.shape[0])
        super().__init__(_b.Ellipsoid(M, c, float(radius)))

    def _contains(self, X: np.ndarray, tol: float) -> np.ndarray | bool:
        e = self.core
        D = X - e.center
        q = np.einsum("...i,ij,...j->...", D, np.linalg.inv(e.shape), D)
        out = np.sqrt(np.maximum(q, 0.0)) <= e.radius + tol
        return bool(out) if np.ndim(out) == 0 else out

    def volume(self) -> float:
        """``r^n √det M`` times the unit ball's volume."""
        from math import gamma, pi

        n, e = self.dim, self.core
        return float(pi ** (n / 2) / gamma(n / 2 + 1) * e.radius ** n
                     * np.sqrt(np.linalg.det(e.shape)))


# --- invariant sets ----------------------------------------------------------------------


@dataclass(frozen=True)
class RPICertificate:
    """Per-facet margins ``b_i − max_{x∈Ω, w∈W} a_iᵀ(A_K x + w)`` (one fresh LP per facet):
    ``ok`` iff every margin is ≥ −``tol`` (the CLI's containment tolerance)."""

    margins: np.ndarray
    tol: float

    @property
    def worst(self) -> float:
        """The smallest margin."""
        return float(self.margins.min()) if self.margins.size else 0.0

    @property
    def ok(self) -> bool:
        """Whether Ω is certified robustly positively invariant."""
        return self.worst >= -self.tol


@dataclass(frozen=True)
class InvariantSet:
    """An invariant set with its certificate: ``set`` (explicit polytope), ``certificate``
    (:class:`RPICertificate`, computed independently), ``epsilon`` (the accuracy achieved:
    0 for a finitely determined maximal set; for ``mrpi_outer``, X_O ⊆ set ⊆ X_O ⊕ B∞(ε)),
    ``iterations``, and for ``mrpi_outer`` the exact implicit set ``implicit``."""

    set: Polytope
    certificate: RPICertificate
    epsilon: float
    iterations: int
    implicit: ConvexSet | None = None


def _core_set(S: ConvexSet | None) -> _CoreSet | None:
    return None if S is None else S.core


@public
def certify_rpi(A_K: ArrayLike, Omega: Polytope, W: ConvexSet | None = None) -> RPICertificate:
    """Certify ``A_K Ω ⊕ W ⊆ Ω`` (robust positive invariance; ``W = None``: positive
    invariance) by one LP per facet over a fresh LP of Ω."""
    cert = _inv.certify_rpi(_matrix(A_K, "A_K"), Omega.H, _core_set(W))
    return RPICertificate(np.asarray(cert.margins), DEFAULT_TOLERANCES.containment)


@public
def max_rpi(A_K: ArrayLike, X: Polytope, W: ConvexSet, *, max_iter: int = 200
            ) -> InvariantSet:
    """The maximal RPI set of ``x⁺ = A_K x + w``, ``w ∈ W``, inside ``X``
    (Kolmanovsky–Gilbert, Assumption 3.3), finitely determined and certified.

    Raises
    ------
    umpc.errors.EmptySetError
        The set is empty (the minimal RPI set is not inside X).
    umpc.errors.NotConvergedError
        Not finitely determined within ``max_iter`` iterations.
    """
    A = _matrix(A_K, "A_K")
    res = _inv.max_rpi(A, X.H, W.core, max_iter=max_iter, name="maximal RPI set")
    P = Polytope._wrap(res.set)
    return InvariantSet(P, certify_rpi(A, P, W), 0.0, res.iterations)


@public
def max_pi(A: ArrayLike, X: Polytope, *, max_iter: int = 200) -> InvariantSet:
    """The maximal positively invariant set of ``x⁺ = A x`` inside ``X``, certified."""
    M = _matrix(A, "A")
    res = _inv.max_pi(M, X.H, max_iter=max_iter, name="maximal PI set")
    P = Polytope._wrap(res.set)
    return InvariantSet(P, certify_rpi(M, P, None), 0.0, res.iterations)


@public
def mrpi_outer(A_K: ArrayLike, W: ConvexSet, eps: float = 1e-4) -> InvariantSet:
    """An RPI ε-outer approximation of the minimal RPI set (Raković et al. 2005):
    ``X_O ⊆ F(α, s) ⊆ X_O ⊕ B∞(ε)``; ``epsilon`` is the ε achieved (≤ ``eps``), ``set``
    the explicit polytope (re-certified RPI), ``implicit`` the exact ``F(α, s)``.

    Raises
    ------
    umpc.errors.AssumptionError
        0 is not in the interior of W.
    umpc.errors.NotConvergedError
        ``A_K`` is not stable enough to reach ``eps``.
    """
    if not eps > 0:
        raise BadInputError(f"eps must be > 0, got {eps}")
    A = _matrix(A_K, "A_K")
    res = _inv.mrpi_outer(A, W.core, float(eps))
    P = Polytope._wrap(res.to_hpolytope())
    return InvariantSet(P, certify_rpi(A, P, W), float(res.epsilon), int(res.s),
                        ConvexSet(res.set))


