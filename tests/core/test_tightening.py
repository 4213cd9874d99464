"""Stage and terminal tightenings f_(k,i) (3.18) and g_i (3.20) by the Remark 3.1
iteration, against hand computations for Example 3.1."""

from __future__ import annotations

import numpy as np
import pytest

from umpc_cli.core.sets.basic import Box, NormBall, reachable_set
from umpc_cli.core.synthesis.common import raise_on_failure, support_sums, tightening_checks
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.5], [1.0]])
K = np.array([[-0.6608532, -1.32605933]])
A_K = A + B @ K
W = Box([-0.1, -0.1], [0.1, 0.1])  # h(W, y) = 0.1 ‖y‖₁
# normalized rows of Example 3.1: ±e₁/100, ±e₂/100, e₂/2 (state), ±1 (input)
C = np.array([[0.01, 0], [-0.01, 0], [0, 0.01], [0, -0.01], [0, 0.5], [0, 0], [0, 0]])
D = np.array([[0.0], [0], [0], [0], [0], [1], [-1]])
ETA = C + D @ K  # η_i = c_i + Kᵀd_i


def test_f_at_k_1_and_2_by_hand() -> None:
    F = support_sums(A_K, W, ETA, 2)
    assert F.shape == (3, 7)
    np.testing.assert_array_equal(F[0], 0.0)  # f_(0,i) = 0: S̃_0 = {0}
    # f_(1,i) = h(W, η_i) = 0.1‖η_i‖₁: 0.001 for the box rows, 0.05 for x₂ ≤ 2,
    # 0.1 (0.66085 + 1.32606) = 0.198691 for the input rows
    np.testing.assert_allclose(F[1], [0.001, 0.001, 0.001, 0.001, 0.05, 0.1986912, 0.1986912],
                               rtol=1e-6)
    # f_(2,i) = f_(1,i) + 0.1‖A_Kᵀη_i‖₁
    second = 0.1 * np.abs(ETA @ A_K).sum(axis=1)
    np.testing.assert_allclose(F[2], F[1] + second, rtol=1e-12)
    # A_K = [[0.66957, 0.33697], [−0.66085, −0.32606]]: row e₁/100 → 0.1·0.01·(0.66957
    # + 0.33697) = 0.00100654
    assert F[2, 0] == pytest.approx(0.001 + 0.001 * (A_K[0, 0] + A_K[0, 1]), rel=1e-12)


def test_g_is_the_last_row_of_the_iteration() -> None:
    r = np.array([[0.0, 0.5], [0.66085, 1.32606]])
    N = 10
    G = support_sums(A_K, W, r, N)
    expected = sum(0.1 * np.abs(r @ np.linalg.matrix_power(A_K, j)).sum(axis=1)
                   for j in range(N))
    np.testing.assert_allclose(G[N], expected, rtol=1e-12)
    # and (3.20): g_i = h(S̃_N, r_i) with S̃_N = ⊕_{j<N} A_Kʲ W (3.11)
    np.testing.assert_allclose(G[N], reachable_set(A_K, W, N).support(r), rtol=1e-12)


def test_sums_are_nondecreasing_and_bounded_by_mrpi() -> None:
    F = support_sums(A_K, W, ETA, 30)
    assert np.all(np.diff(F, axis=0) >= 0)
    # the limit is h(X_O, η_i) < 1 (3.16): 0.0025 (box rows), 0.125, 0.2974 (papers.md §2)
    np.testing.assert_allclose(F[-1], [0.0025, 0.0025, 0.0025, 0.0025, 0.125, 0.2974, 0.2974],
                               atol=6e-5)


def test_two_norm_ball_disturbance_uses_euclidean_norms() -> None:
    Wb = NormBall(2, 1.0, np.zeros(2))
    F = support_sums(A_K, Wb, ETA, 3)
    for k in range(1, 4):
        expected = sum(np.linalg.norm(ETA @ np.linalg.matrix_power(A_K, j), axis=1)
                       for j in range(k))
        np.testing.assert_allclose(F[k], expected, rtol=1e-12)


def test_zero_horizon() -> None:
    F = support_sums(A_K, W, ETA, 0)
    assert F.shape == (1, 7) and not F.any()


def test_tightening_check_names_the_worst_row_and_step() -> None:
    labels = ["state[0]", "input[0]"]
    margins = np.array([[1.0, 0.9], [0.8, -0.2], [0.5, 0.4]])
    c = tightening_checks("stage", margins, lambda i: labels[i])
    assert not c.ok and c.value == pytest.approx(-0.2)
    assert "input[0]" in c.detail and "step 1" in c.detail
    assert tightening_checks("t", np.array([0.3, 0.1]), lambda i: f"facet {i}").ok
    with pytest.raises(AssumptionError, match="check 'stage' failed") as exc:
        raise_on_failure([Check("ok", True, 1.0, ""), c], "tube-tvcs")
    assert exc.value.check == "stage"
