"""The mean and covariance a moment-based design uses (issue 28.1): exact where a closed form
exists (checked against numerical integration), a safe pair ``M ⪰ E[(w − c)(w − c)ᵀ]``
otherwise (checked against the integrated second moment about c)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import multivariate_normal, norm

from umpc_cli.core.distributions import (
    Empirical,
    Gaussian,
    TruncatedGaussian,
    UniformOnSet,
    VerticesOf,
)
from umpc_cli.core.moments import design_moments, polytope_moments
from umpc_cli.core.sets.basic import Box, Ellipsoid, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope


def _moments_2d(density, H: HPolytope):
    """Mean and covariance of an (unnormalized) smooth 2-D density on the polygon H, by
    dblquad with the polygon's y-limits as functions of x (no discontinuous integrand)."""
    h = H.support(np.vstack([np.eye(2), -np.eye(2)]))
    A, b = H.A, H.b

    def y_lim(x, sign):
        rows = A[:, 1] * sign > 1e-15
        return sign * np.min((b[rows] - A[rows, 0] * x) / (A[rows, 1] * sign))

    def quad(f):
        return integrate.dblquad(lambda y, x: f(x, y) * density(x, y), -h[2], h[0],
                                 lambda x: y_lim(x, -1.0), lambda x: y_lim(x, 1.0),
                                 epsabs=1e-14, epsrel=1e-11)[0]
    Z = quad(lambda x, y: 1.0)
    m = np.array([quad(lambda x, y: x), quad(lambda x, y: y)]) / Z
    C = np.array([[quad(lambda x, y: (x - m[0]) ** 2), quad(lambda x, y: (x - m[0]) * (y - m[1]))],
                  [0.0, quad(lambda x, y: (y - m[1]) ** 2)]]) / Z
    C[1, 0] = C[0, 1]
    return m, C


def test_truncated_gaussian_box_diagonal_is_exact_against_quadrature() -> None:
    mu, sd = np.array([0.005, -0.01, 0.3]), np.array([0.01, 0.02, 1.0])
    lo, up = np.array([-0.02, -0.015, 0.0]), np.array([0.02, 0.05, 2.5])
    got = design_moments(TruncatedGaussian(Gaussian(mu, np.diag(sd**2)), Box(lo, up)))
    assert got.exact and "exact" in got.how
    for i in range(3):  # each coordinate: ∫ x φ / ∫ φ on [lo, up], independent of scipy.truncnorm
        def phi(x, i=i):
            return norm.pdf(x, mu[i], sd[i])
        Z = integrate.quad(phi, lo[i], up[i], epsabs=1e-14)[0]
        m = integrate.quad(lambda x: x * phi(x), lo[i], up[i], epsabs=1e-14)[0] / Z
        v = integrate.quad(lambda x, m=m: (x - m) ** 2 * phi(x), lo[i], up[i],
                           epsabs=1e-16)[0] / Z
        assert got.mean[i] == pytest.approx(m, rel=1e-9, abs=1e-14)
        assert got.cov[i, i] == pytest.approx(v, rel=1e-7)
    assert np.count_nonzero(got.cov - np.diag(np.diag(got.cov))) == 0
    # the truncated law is narrower than the Gaussian, and shifted towards the box
    assert np.all(np.diag(got.cov) < sd**2) and got.mean[2] > mu[2]


@pytest.mark.parametrize(("S", "mu"), [
    (Box(np.array([-0.02, -0.02]), np.array([0.02, 0.02])), np.zeros(2)),      # symmetric
    # not symmetric, μ outside the box: the untruncated (μ, Σ) would not be safe here
    (Box(np.array([-0.02, -0.02]), np.array([0.02, 0.02])), np.array([0.03, 0.0])),
    (HPolytope(np.array([[1.0, 0], [0, 1], [-1, -1]]), np.full(3, 0.02)), np.zeros(2)),
])
def test_truncated_gaussian_correlated_pair_is_safe(S, mu) -> None:
    Sigma = np.array([[1.0e-4, 6.0e-5], [6.0e-5, 1.5e-4]])
    got = design_moments(TruncatedGaussian(Gaussian(mu, Sigma), S))
    assert not got.exact
    G = multivariate_normal(mu, Sigma)
    m, C = _moments_2d(lambda x, y: G.pdf([x, y]), S.to_hpolytope())
    second = C + np.outer(m - got.mean, m - got.mean)  # E[(w − c)(w − c)ᵀ], c = got.mean
    assert np.linalg.eigvalsh(got.cov - second).min() >= -1e-12  # M ⪰ it: Chebyshev holds
    assert np.linalg.eigvalsh(Sigma - C).min() >= -1e-12  # Brascamp–Lieb, as used
    naive = C + np.outer(m - mu, m - mu)  # the untruncated pair (μ, Σ), about μ
    assert (np.linalg.eigvalsh(Sigma - naive).min() < 0) == (mu[0] == 0.03)


@pytest.mark.parametrize("S", [
    HPolytope(np.array([[1.0, 0], [0, 1], [-1, -1]]), np.array([1.0, 2.0, 0.5])),
    NormBall(1.0, 0.3, np.array([0.1, -0.2])),
    NormBall(np.inf, 0.3, np.array([0.1, -0.2])),
    VPolytope(np.array([[0, 0], [2.0, 0], [0.5, 1.0], [1.5, 1.2], [0.2, 0.9]])),
])
def test_uniform_on_a_polytope_is_exact_against_quadrature(S) -> None:
    got = design_moments(UniformOnSet(S))
    assert got is not None and got.exact
    m, C = _moments_2d(lambda x, y: 1.0, S.to_hpolytope())
    np.testing.assert_allclose(got.mean, m, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got.cov, C, rtol=1e-9, atol=1e-12)


def test_polytope_moments_closed_forms() -> None:
    # triangle (0,0), (1,0), (0,1): mean (1/3, 1/3), cov [[1/18, −1/36], [−1/36, 1/18]]
    m, C = polytope_moments(np.array([[0.0, 0], [1, 0], [0, 1]]))
    np.testing.assert_allclose(m, [1 / 3, 1 / 3], atol=1e-15)
    np.testing.assert_allclose(C, [[1 / 18, -1 / 36], [-1 / 36, 1 / 18]], atol=1e-15)
    # a box in 3-D: the box formula (b − a)²/12
    V = np.array([[x, y, z] for x in (0, 2) for y in (-1, 1) for z in (0, 0.5)], float)
    m, C = polytope_moments(V)
    np.testing.assert_allclose(m, [1, 0, 0.25], atol=1e-14)
    np.testing.assert_allclose(C, np.diag([4 / 12, 4 / 12, 0.25 / 12]), atol=1e-14)
    assert polytope_moments(np.array([[0.0, 0], [1, 1], [2, 2]])) is None  # flat
    # beyond dimension 6 the triangulation is not attempted (an 8-cube took 19 s)
    cube7 = np.array(list(itertools.product([-1.0, 1.0], repeat=7)))
    assert polytope_moments(cube7) is None
    m, C = polytope_moments(cube7[:, :6][::2])  # the 6-cube: still exact
    np.testing.assert_allclose(C, np.eye(6) / 3, atol=1e-13)


def test_other_laws() -> None:
    V = np.array([[1.0, 0], [0, 1], [-1, -1]])
    got = design_moments(VerticesOf(V))
    np.testing.assert_allclose(got.mean, 0, atol=1e-15)
    np.testing.assert_allclose(got.cov, V.T @ V / 3)
    E = Ellipsoid(np.diag([4.0, 1.0]), np.zeros(2), 1.0)
    np.testing.assert_allclose(design_moments(UniformOnSet(E)).cov, np.diag([1.0, 0.25]))
    rows = np.random.default_rng(0).standard_normal((50, 2))
    np.testing.assert_allclose(design_moments(Empirical(rows)).cov, np.cov(rows.T))
    assert design_moments(None) is None
