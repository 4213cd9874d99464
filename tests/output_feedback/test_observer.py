"""The observer gain L (core/synthesis/observer.py): the steady-state Kalman gain against
a hand-solved scalar Riccati equation, pole placement, and the checks (A, C) detectable and
A − LC Schur."""

from __future__ import annotations

import numpy as np
import pytest

from umpc_cli.core.distributions import Gaussian, LinearMap, UniformOnSet, VerticesOf
from umpc_cli.core.sets.basic import Box, LinearImage
from umpc_cli.core.synthesis import observer as obs
from umpc_cli.errors import AssumptionError


def test_scalar_kalman_gain_is_the_riccati_solution() -> None:
    """x⁺ = a x + w, y = x + v: P = a²P + q − a²P²/(P + r), L = aP/(P + r)."""
    a, q, r = 1.2, 0.04, 0.01
    # a²P²/(P+r) = a²P + q − P  ⇔  P² (1 − a²) ... solved as the positive root of
    # P² + (r − a² r − q) P − q r = 0
    b = r - a * a * r - q
    P = (-b + np.sqrt(b * b + 4 * q * r)) / 2
    o = obs.observer(np.array([[a]]), np.eye(1), Q_w=np.array([[q]]), R_v=np.array([[r]]))
    assert o.form == "kalman"
    np.testing.assert_allclose(o.L, [[a * P / (P + r)]], rtol=1e-4)  # the 1e-6 regularization
    assert o.rho == pytest.approx(abs(a - o.L[0, 0]))


def test_double_integrator_kalman_is_schur() -> None:
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    o = obs.observer(A, C, Q_w=np.eye(2) * 0.02 ** 2 / 3, R_v=np.eye(1) * 0.01 / 3)
    assert 0 < o.rho < 1 and o.L.shape == (2, 1)
    # exact measurement, flat disturbance: singular Q_w and R_v, regularized
    o0 = obs.observer(A, C, Q_w=np.diag([0.0, 1.0]), R_v=np.zeros((1, 1)))
    assert o0.rho < 1


def test_detectability_and_schur_are_checked() -> None:
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(AssumptionError, match="not detectable") as exc:
        obs.observer(A, np.array([[0.0, 1.0]]))
    assert exc.value.check == "measurement.C"
    with pytest.raises(AssumptionError, match="not Schur") as exc:
        obs.observer(A, np.array([[1.0, 0.0]]), L=np.array([[3.0], [3.0]]))
    assert exc.value.check == "feedback.L"
    # a stable unobserved mode is detectable
    obs.check_detectable(np.diag([0.5, 1.1]), np.array([[0.0, 1.0]]))


def test_pole_placement() -> None:
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    o = obs.observer(A, C, poles=np.array([0.1, 0.3]))
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - o.L @ C).real), [0.1, 0.3],
                               atol=1e-10)
    assert o.form == "poles" and o.rho == pytest.approx(0.3)


def test_covariances() -> None:
    W = Box(np.array([-0.1, -0.2]), np.array([0.1, 0.2]))
    np.testing.assert_allclose(obs.covariance(None, W, 2), np.diag([0.2**2, 0.4**2]) / 12)
    np.testing.assert_allclose(obs.covariance(UniformOnSet(W), W, 2),
                               np.diag([0.2**2, 0.4**2]) / 12)
    V = VerticesOf(W.vertices())
    np.testing.assert_allclose(obs.covariance(V, W, 2), np.diag([0.1**2, 0.2**2]), atol=1e-15)
    G = LinearMap(np.array([[1.0], [2.0]]), Gaussian(np.zeros(1), np.eye(1)))
    np.testing.assert_allclose(obs.covariance(G, None, 2), [[1, 2], [2, 4]])
    # a flat set without a closed form: the uniform law on its bounding box
    F = LinearImage(np.array([[1.0], [1.0]]), Box(np.array([-1.0]), np.array([1.0])))
    np.testing.assert_allclose(obs.covariance(None, F, 2), np.eye(2) * 4 / 12)
    assert not obs.covariance(None, None, 3).any()
