"""The mean and covariance a moment-based design may use (smpc-ppi, Assumption 4.1-3).

The Chebyshev set (4.12) ``E(M, c, n/ε) = {w : (w − c)ᵀM⁻¹(w − c) ≤ n/ε}`` has
``Pr(w ∈ E) ≥ 1 − ε`` whenever ``M ⪰ E[(w − c)(w − c)ᵀ]`` (Markov's inequality on
``(w − c)ᵀM⁻¹(w − c)``, whose mean is ``tr(M⁻¹E[(w − c)(w − c)ᵀ]) ≤ n``). So a design may use
the exact ``(μ, Σ)``, or any ``(c, M)`` with that domination: a *safe* pair. What each law
gives:

* given moments (gaussian, moments): as given, exact;
* uniform on a box, a 2-norm ball, an ellipsoid: closed forms; on any other polytope
  (``polytope``, ``vertices``, 1- and ∞-norm balls) of dimension ≤ 6: exact, by a Delaunay
  triangulation (mean and second moment of each simplex in closed form, weighted by
  volume); beyond that none (give ``moments``);
* vertices: the mean and covariance of the finite law, exact;
* samples: the sample mean and (unbiased) covariance of the rows, the law drawn from;
* a Gaussian ``N(μ, Σ)`` truncated to a convex set S:
  - S a box and Σ diagonal: the coordinates are independent truncated normals, exact
    (``scipy.stats.truncnorm``);
  - S centrally symmetric about μ: the mean is μ (symmetry), and ``Cov ⪯ Σ`` because the
    truncated density is Gaussian times a log-concave factor (Brascamp & Lieb 1976,
    Thm 4.1, with f linear): ``(μ, Σ)`` is safe, conservative;
  - otherwise no closed form: ``Cov ⪯ Σ`` still holds, and the mean is estimated from
    ``N`` draws with a Hoeffding bound ``a`` on ``‖μ̂ − μ_T‖`` (w lies in the bounding box
    of S); ``(μ̂, Σ + a²I)`` is safe with probability ≥ ``1 − β`` over those draws
    (``β = 10⁻⁹``, fixed seed: the design stays reproducible).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np

from umpc_cli.core.distributions import (
    Distribution,
    Empirical,
    Gaussian,
    Moments,
    TruncatedGaussian,
    UniformOnSet,
    VerticesOf,
)
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, NormBall

MAX_TRIANGULATED_DIM = 6
"""Uniform laws on polytopes are triangulated up to this dimension (a 6-cube: 0.03 s; an
8-cube already 19 s), and up to :data:`MAX_TRIANGULATED_VERTICES` vertices."""
MAX_TRIANGULATED_VERTICES = 2000
MEAN_DRAWS = 200_000
"""Draws of a truncated Gaussian without a closed-form mean (Hoeffding bound below)."""
MEAN_CONFIDENCE_BETA = 1e-9
"""The probability that the Hoeffding bound on the estimated mean fails."""
MEAN_SEED = 0


@dataclass(frozen=True, eq=False)
class DesignMoments:
    """``mean = c`` and ``cov = M`` with ``M ⪰ E[(w − c)(w − c)ᵀ]``; ``exact`` when they are
    the law's own mean and covariance; ``how`` says where they come from."""

    mean: np.ndarray
    cov: np.ndarray
    exact: bool
    how: str
    beta: float = 0.0  # probability that the pair is not safe (estimated mean only)


def design_moments(d: Distribution | None) -> DesignMoments | None:
    """The safe moment pair of a law (see the module docstring); ``None`` if none is known."""
    if d is None:
        return None
    if isinstance(d, Gaussian | Moments):
        return DesignMoments(np.asarray(d.mu, float), np.atleast_2d(d.sigma), True, "given")
    if isinstance(d, TruncatedGaussian):
        return truncated_gaussian_moments(d)
    if isinstance(d, UniformOnSet):
        got = uniform_moments(d.support)
        return None if got is None else DesignMoments(*got, True, "uniform on the set, exact")
    if isinstance(d, VerticesOf):
        return DesignMoments(d.mean, d.cov, True, "uniform over the vertices, exact")
    if isinstance(d, Empirical):
        return DesignMoments(d.mean, d.cov, True, "sample mean and covariance of the rows")
    if d.mean is not None and d.cov is not None:
        return DesignMoments(np.asarray(d.mean, float), np.atleast_2d(d.cov), True, "given")
    return None


# --- uniform laws --------------------------------------------------------------------------


def uniform_moments(S: ConvexSet) -> tuple[np.ndarray, np.ndarray] | None:
    """Mean and covariance of the uniform law on S (``None``: S not full-dimensional or not
    polytopic, ellipsoids and 2-balls aside)."""
    U = UniformOnSet(S)
    if isinstance(S, Box | Ellipsoid) or (isinstance(S, NormBall) and S.p == 2):
        return U.mean, U.cov
    if not S.is_polytopic:
        return None
    return polytope_moments(S.vertices())


def polytope_moments(V: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Mean and covariance of the uniform law on conv(V) (rows), exact up to rounding.

    Each simplex ``T = conv(v_0..v_n)`` of a Delaunay triangulation has volume
    ``|det[v_1 − v_0, …, v_n − v_0]|/n!``, mean ``Σv_i/(n+1)`` and second moment
    ``E[wwᵀ] = (Σ v_iv_iᵀ + (Σv_i)(Σv_i)ᵀ)/((n+1)(n+2))``; the hull's moments are the
    volume-weighted sums. ``None`` when conv(V) is flat, or beyond
    :data:`MAX_TRIANGULATED_DIM` / :data:`MAX_TRIANGULATED_VERTICES` (the triangulation's
    size grows exponentially with n).
    """
    V = np.atleast_2d(np.asarray(V, dtype=float))
    n = V.shape[1]
    if n > MAX_TRIANGULATED_DIM or len(V) > MAX_TRIANGULATED_VERTICES:
        return None
    if n == 1:
        a, b = float(V.min()), float(V.max())
        return (None if b <= a else (np.array([(a + b) / 2]), np.array([[(b - a) ** 2 / 12]])))
    from scipy.spatial import Delaunay, QhullError

    c0 = V.mean(axis=0)  # centred first: less cancellation in the second moment
    Vc = V - c0
    try:
        tri = Delaunay(Vc)
    except (QhullError, ValueError):
        return None
    T = Vc[tri.simplices]  # (simplices, n+1, n)
    vol = np.abs(np.linalg.det(T[:, 1:] - T[:, :1])) / factorial(n)
    total = float(vol.sum())
    if not total > 0:
        return None
    s = T.sum(axis=1)  # (simplices, n)
    mean = (vol @ s) / ((n + 1) * total)
    outer = np.einsum("kij,kil->kjl", T, T) + np.einsum("ki,kj->kij", s, s)
    second = np.einsum("k,kij->ij", vol, outer) / ((n + 1) * (n + 2) * total)
    cov = second - np.outer(mean, mean)
    return mean + c0, 0.5 * (cov + cov.T)


# --- truncated Gaussian --------------------------------------------------------------------


def _box_of(S: ConvexSet) -> Box | None:
    if isinstance(S, Box):
        return S
    if isinstance(S, NormBall) and np.isinf(S.p):
        return Box(S.center - S.radius, S.center + S.radius)
    return None


def symmetric_about(S: ConvexSet, c: np.ndarray) -> bool:
    """S centrally symmetric about c (boxes, balls, ellipsoids; others: no)."""
    if isinstance(S, Box):
        return bool(np.allclose(0.5 * (S.lower + S.upper), c))
    if isinstance(S, NormBall | Ellipsoid):
        return bool(np.allclose(S.center, c))
    return False


def truncated_gaussian_moments(d: TruncatedGaussian) -> DesignMoments:
    """The safe pair of ``N(μ, Σ)`` conditioned on the convex support (module docstring)."""
    mu, Sigma, S = np.asarray(d.base.mu, float), np.atleast_2d(d.base.sigma), d.support
    box = _box_of(S)
    if box is not None and np.count_nonzero(Sigma - np.diag(np.diag(Sigma))) == 0:
        from scipy.stats import truncnorm

        sd = np.sqrt(np.diag(Sigma))
        mean, var = mu.copy(), np.zeros_like(mu)
        on = sd > 0
        a, b = (box.lower[on] - mu[on]) / sd[on], (box.upper[on] - mu[on]) / sd[on]
        m_, v_ = truncnorm.stats(a, b, loc=mu[on], scale=sd[on], moments="mv")
        mean[on], var[on] = m_, v_
        return DesignMoments(mean, np.diag(var), True,
                             "truncated normal per coordinate (box, diagonal cov), exact")
    if symmetric_about(S, mu):
        return DesignMoments(mu, Sigma, False, "mean μ by symmetry of the set about μ; "
                             "covariance bounded by Σ (Brascamp–Lieb), conservative")
    rng = np.random.default_rng(MEAN_SEED)
    draws = d.sample(rng, MEAN_DRAWS)
    E = np.vstack([np.eye(mu.size), -np.eye(mu.size)])
    h = S.support(E)
    width = h[: mu.size] + h[mu.size:]  # bounding box of S
    a2 = float(np.sum(width**2) * np.log(2 * mu.size / MEAN_CONFIDENCE_BETA)
               / (2 * MEAN_DRAWS))
    return DesignMoments(
        draws.mean(axis=0), Sigma + a2 * np.eye(mu.size), False,
        f"no closed form: mean from {MEAN_DRAWS} draws, ‖error‖ ≤ {np.sqrt(a2):.2g} with "
        f"probability 1 − {MEAN_CONFIDENCE_BETA:g} (Hoeffding); covariance bounded by "
        f"Σ + {a2:.2g}·I (Brascamp–Lieb), conservative", MEAN_CONFIDENCE_BETA)
