"""Exact Clopper–Pearson bounds against scipy.stats' reference implementation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from umpc_cli.core.verification.stats import (
    clopper_pearson,
    clopper_pearson_lower,
    clopper_pearson_vec,
)

CASES = [(0, 10), (1, 10), (5, 10), (10, 10), (3, 1000), (99880, 100000), (0, 1), (1, 1)]


@pytest.mark.parametrize("k,n", CASES)
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_two_sided_matches_scipy_binomtest_exact(k: int, n: int, confidence: float) -> None:
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="exact")
    ci = clopper_pearson(k, n, confidence)
    assert ci.lower == pytest.approx(ref.low, abs=1e-12)
    assert ci.upper == pytest.approx(ref.high, abs=1e-12)
    assert ci.estimate == k / n


@pytest.mark.parametrize("k,n", CASES)
def test_one_sided_lower_matches_scipy(k: int, n: int) -> None:
    ref = stats.binomtest(k, n, alternative="greater").proportion_ci(
        confidence_level=0.99, method="exact")
    assert clopper_pearson_lower(k, n, 0.99) == pytest.approx(ref.low, abs=1e-12)


def test_vectorized_equals_scalar() -> None:
    ks = np.array([k for k, n in CASES if n == 10])
    lo, hi = clopper_pearson_vec(ks, 10, 0.95)
    for k, a, b in zip(ks, lo, hi, strict=True):
        ci = clopper_pearson(int(k), 10, 0.95)
        assert (a, b) == pytest.approx((ci.lower, ci.upper), abs=1e-12)


def test_all_successes_closed_form() -> None:
    """k = n: the one-sided lower bound is (1 − confidence)^(1/n) (how `--missions auto`
    arrives at 459 missions for 0.99 at 99 %)."""
    assert clopper_pearson_lower(459, 459, 0.99) == pytest.approx(0.01 ** (1 / 459))
    assert clopper_pearson_lower(458, 458, 0.99) < 0.99 <= clopper_pearson_lower(459, 459, 0.99)


def test_bad_n_is_rejected() -> None:
    with pytest.raises(ValueError):
        clopper_pearson(0, 0)
