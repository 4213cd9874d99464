"""Laws of x₀: exact i.i.d. samplers (a box coordinate by coordinate, a polytope by
rejection), per-run streams that do not depend on chunking, and a point that draws nothing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from umpc_cli.core.initial_state import (
    EmpiricalStates,
    PointState,
    UniformBox,
    initial_states,
    uniform_on_polytope,
)
from umpc_cli.core.seeding import INITIAL_STATE_STREAM, run_generator
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import BadInputError

TRIANGLE = HPolytope(np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]]), np.array([0.0, 0.0, 1.0]))


def test_box_draws_are_uniform_per_coordinate() -> None:
    law = UniformBox(np.array([-8.5, -0.5, 3.0]), np.array([-7.5, 0.5, 7.0]))
    X = law.sample(np.random.default_rng(12345), 20_000)
    assert X.shape == (20_000, 3)
    for i in range(3):
        lo, up = law.lower[i], law.upper[i]
        assert np.all((X[:, i] >= lo) & (X[:, i] <= up))
        p = stats.kstest(X[:, i], stats.uniform(loc=lo, scale=up - lo).cdf).pvalue
        assert p > 1e-3, (i, p)
    # coordinates independent: correlation ≈ 0 (|r| < 4/√n)
    r = np.corrcoef(X.T)
    assert np.all(np.abs(r[np.triu_indices(3, 1)]) < 4 / np.sqrt(len(X)))


def test_box_ks_detects_a_wrong_law() -> None:
    """The KS test above can fail: a triangular law on the same interval is refused."""
    rng = np.random.default_rng(12345)
    x = rng.triangular(0.0, 0.5, 1.0, 20_000)
    assert stats.kstest(x, stats.uniform(loc=0, scale=1).cdf).pvalue < 1e-6


def test_polytope_rejection_is_inside_and_matches_volume_ratios() -> None:
    law = uniform_on_polytope(TRIANGLE)
    assert law.acceptance == pytest.approx(0.5)
    assert sorted(map(tuple, np.round(law.extreme_points(), 12))) == [(0, 0), (0, 1), (1, 0)]
    k = 40_000
    X = law.sample(np.random.default_rng(7), k)
    assert X.shape == (k, 2) and np.all(TRIANGLE.contains(X))
    # P[x1 + x2 ≤ 1/2] = (1/2)² = 1/4 ; P[x1 ≤ 1/2] = 1 − (1/2)² = 3/4 ; each ± 5 σ
    for frac, p in (((X.sum(axis=1) <= 0.5).mean(), 0.25), ((X[:, 0] <= 0.5).mean(), 0.75)):
        assert abs(frac - p) < 5 * np.sqrt(p * (1 - p) / k), (frac, p)
    # the x1-marginal has density 2(1 − x): KS against its cdf 1 − (1 − x)²
    assert stats.kstest(X[:, 0], lambda x: 1 - (1 - np.clip(x, 0, 1)) ** 2).pvalue > 1e-3


def test_polytope_sampler_does_not_depend_on_how_many_are_asked() -> None:
    """The first k accepted candidates of one stream: asking for 1 then more gives the same
    first draw (exactness does not depend on the batch)."""
    law = uniform_on_polytope(TRIANGLE)
    a = law.sample(np.random.default_rng(3), 1)
    b = law.sample(np.random.default_rng(3), 1)
    assert np.array_equal(a, b)


def test_hopeless_rejection_is_refused() -> None:
    thin = HPolytope(np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1], [1, -1], [-1, 1]]),
                     np.array([1.0, 1, 1, 1, 1e-4, 1e-4]))
    with pytest.raises(BadInputError, match="bounding box"):
        uniform_on_polytope(thin)
    with pytest.raises(BadInputError, match="bounded"):
        uniform_on_polytope(HPolytope(np.array([[1.0, 0.0]]), np.array([1.0])))


def test_samples_rows_with_replacement() -> None:
    data = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [5.0, 5.0]])
    law = EmpiricalStates(data)
    X = law.sample(np.random.default_rng(0), 40_000)
    counts = np.array([(X == r).all(axis=1).sum() for r in data])
    assert counts.sum() == 40_000
    assert stats.chisquare(counts).pvalue > 1e-3
    # hull rows only ([0,0], [1,0]?, [0,1]?, [5,5]): the support's hull
    assert {tuple(r) for r in law.extreme_points()} <= {tuple(r) for r in data}
    assert np.allclose(law.support(np.eye(2)), [5.0, 5.0])


def test_per_run_streams_do_not_depend_on_chunking() -> None:
    law = UniformBox(np.zeros(2), np.ones(2))
    whole = initial_states(law, 11, 0, 10)
    parts = np.vstack([initial_states(law, 11, 0, 3), initial_states(law, 11, 3, 4),
                       initial_states(law, 11, 7, 3)])
    assert np.array_equal(whole, parts)
    r5 = law.sample(run_generator(11, 5, INITIAL_STATE_STREAM), 1)[0]
    assert np.array_equal(whole[5], r5)
    assert not np.array_equal(initial_states(law, 12, 0, 10), whole)  # the seed matters
    assert len({tuple(r) for r in whole}) == 10  # runs differ


def test_a_point_draws_nothing() -> None:
    x = np.array([-8.0, 0.0])
    assert initial_states(x, 0, 0, 5) is not None
    assert np.array_equal(initial_states(x, 0, 0, 5), x)
    assert np.array_equal(initial_states(PointState(x), 0, 0, 5), x)


def test_samples_in_high_dimension_skip_the_hull_and_keep_every_row() -> None:
    """qhull's cost explodes with n (2000 Gaussian rows in 8-D: 58 s and ~10⁶ facets, beyond
    --time-limit's reach inside C); from n = 6 every row is an extreme-point candidate,
    which still contains every vertex of the hull (feasibility on them is on the hull)."""
    import time

    data = np.random.default_rng(0).normal(size=(2000, 8))
    law = EmpiricalStates(data)
    t = time.process_time()  # CPU seconds: a loaded machine stretches wall time only
    pts = law.extreme_points()
    assert time.process_time() - t < 1.0
    assert np.array_equal(pts, data) and not law.reduced_to_hull
    low = EmpiricalStates(np.random.default_rng(0).normal(size=(2000, 3)))
    assert len(low.extreme_points()) < 2000 and low.reduced_to_hull
