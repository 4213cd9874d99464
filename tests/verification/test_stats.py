"""Exact Clopper–Pearson bounds against scipy.stats' reference implementation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from umpc_cli.core.verification.stats import (
    clopper_pearson,
    clopper_pearson_lower,
    clopper_pearson_upper,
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


@pytest.mark.parametrize("k,n", CASES)
@pytest.mark.parametrize("confidence", [0.9, 0.99])
def test_one_sided_upper_matches_scipy(k: int, n: int, confidence: float) -> None:
    ref = stats.binomtest(k, n, alternative="less").proportion_ci(
        confidence_level=confidence, method="exact")
    assert clopper_pearson_upper(k, n, confidence) == pytest.approx(ref.high, abs=1e-12)
    assert ref.low == 0.0


def test_one_sided_bounds_mirror_each_other() -> None:
    """upper(k, n) = 1 − lower(n − k, n): failures are successes of the complement."""
    for k, n in CASES:
        assert clopper_pearson_upper(k, n, 0.95) == pytest.approx(
            1 - clopper_pearson_lower(n - k, n, 0.95), abs=1e-12)


def test_default_confidence_is_99_percent() -> None:
    assert clopper_pearson_lower(7, 10) == clopper_pearson_lower(7, 10, 0.99)
    assert clopper_pearson_upper(7, 10) == clopper_pearson_upper(7, 10, 0.99)
    assert clopper_pearson(7, 10) == clopper_pearson(7, 10, 0.99)
    lo, hi = clopper_pearson_vec(np.array([7]), 10)
    assert (lo[0], hi[0]) == pytest.approx(
        (clopper_pearson(7, 10).lower, clopper_pearson(7, 10).upper), abs=1e-12)


@pytest.mark.parametrize("confidence", [0.8, 0.99])
def test_vectorized_equals_scalar_over_every_count(confidence: float) -> None:
    """All k = 0..n for n = 7 (both ends included), at more than one level."""
    ks = np.arange(8)
    lo, hi = clopper_pearson_vec(ks, 7, confidence)
    for k, a, b in zip(ks, lo, hi, strict=True):
        ci = clopper_pearson(int(k), 7, confidence)
        assert (a, b) == pytest.approx((ci.lower, ci.upper), abs=1e-12)
    assert lo[0] == 0.0 and hi[-1] == 1.0


def test_interval_fields_and_bad_n() -> None:
    ci = clopper_pearson(3, 12, 0.9)
    assert (ci.k, ci.n, ci.estimate, ci.confidence) == (3, 12, 0.25, 0.9)
    for f in (clopper_pearson, clopper_pearson_lower, clopper_pearson_upper):
        with pytest.raises(ValueError, match="needs n ≥ 1"):
            f(0, 0)
        f(1, 1)  # n = 1 is valid
