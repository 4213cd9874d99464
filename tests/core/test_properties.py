"""Property tests (hypothesis, derandomized by the ``ci`` profile; bounded elements).

Random stable 2-D closed loops ``A_K = ρ T R(θ) T⁻¹`` (rotation × contraction ρ ≤ 0.8,
made non-normal by a shear T), box or polytopic W and X_0 boxes large enough that the
maximal RPI set is nonempty.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from umpc_cli.core.sets.basic import Box, Ellipsoid, MinkowskiSum, VPolytope
from umpc_cli.core.sets.invariant import certify_rpi, max_rpi
from umpc_cli.core.sets.ops import pontryagin_difference
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope, remove_redundancy

unit = st.floats(0.0, 1.0, allow_nan=False)
seeds = st.integers(0, 2**32 - 1)


@st.composite
def stable_closed_loop(draw: st.DrawFn) -> np.ndarray:
    theta = draw(st.floats(0.0, 2 * np.pi))
    rho = draw(st.floats(0.1, 0.8))
    shear = draw(st.floats(-1.0, 1.0))
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    T = np.array([[1.0, shear], [0.0, 1.0]])
    return rho * T @ R @ np.linalg.inv(T)


@st.composite
def small_w(draw: st.DrawFn) -> Box | VPolytope:
    """A box [−a, b] (0 inside) or a random polygon around 0, within the 0.1-box."""
    if draw(st.booleans()):
        lo = [-draw(st.floats(0.01, 0.1)) for _ in range(2)]
        up = [draw(st.floats(0.01, 0.1)) for _ in range(2)]
        return Box(lo, up)
    rng = np.random.default_rng(draw(seeds))
    t = np.sort(rng.uniform(0, 2 * np.pi, 6))
    r = rng.uniform(0.02, 0.1, 6)
    V = np.column_stack([r * np.cos(t), r * np.sin(t)])
    V = np.vstack([V, [[0.03, 0], [-0.03, 0], [0, 0.03], [0, -0.03]]])  # 0 ∈ int W
    return VPolytope(V)


def vertices_of(W: Box | VPolytope) -> np.ndarray:
    return W.vertices() if isinstance(W, Box) else W.V


def convex_combinations(V: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    lam = rng.dirichlet(np.full(V.shape[0], 0.5), size=count)
    return lam @ V


def random_polygon(rng: np.random.Generator, k: int = 8) -> HPolytope:
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    r = rng.uniform(0.5, 2.0, k)
    V = np.column_stack([r * np.cos(t), r * np.sin(t)])
    return hull_to_hpolytope(np.vstack([V, 0.4 * np.vstack([np.eye(2), -np.eye(2)])]))


@settings(max_examples=60)
@given(A_K=stable_closed_loop(), W=small_w(), half=st.lists(st.floats(3.0, 6.0), min_size=2,
                                                              max_size=2), seed=seeds)
def test_max_rpi_points_stay_inside_under_vertex_disturbances(
        A_K: np.ndarray, W: Box | VPolytope, half: list[float], seed: int) -> None:
    X0 = Box([-half[0], -half[1]], half).to_hpolytope()
    res = max_rpi(A_K, X0, W, max_iter=100)
    X_f = res.set
    rng = np.random.default_rng(seed)
    V = X_f.vertices()
    X = np.vstack([V, convex_combinations(V, 200, rng)])
    Wv = vertices_of(W)
    succ = (X @ A_K.T)[:, None, :] + Wv[None, :, :]  # every point × every vertex of W
    assert np.all(X_f.contains(succ.reshape(-1, 2), tol=1e-7))
    assert np.all(X0.contains(X, tol=1e-9))  # inside the constraint set
    assert certify_rpi(A_K, X_f, W).worst >= -1e-7


@settings(max_examples=60)
@given(seed=seeds, scale=st.floats(0.1, 3.0))
def test_support_of_minkowski_sum_is_sum_of_supports(seed: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    V1, V2 = rng.normal(size=(5, 2)), rng.normal(size=(4, 2))
    P1, P2 = VPolytope(V1), VPolytope(V2)
    L = rng.normal(size=(2, 2))
    E = Ellipsoid(L @ L.T + 0.1 * np.eye(2), rng.normal(size=2), radius=scale)
    Y = rng.normal(size=(30, 2))
    # independent: the sum of two V-polytopes is the hull of all pairwise vertex sums
    pair = VPolytope((V1[:, None, :] + V2[None, :, :]).reshape(-1, 2))
    np.testing.assert_allclose(MinkowskiSum((P1, P2)).support(Y), pair.support(Y), rtol=1e-12)
    np.testing.assert_allclose(MinkowskiSum((P1, E, P2)).support(Y),
                               P1.support(Y) + E.support(Y) + P2.support(Y), rtol=1e-12)
    np.testing.assert_allclose(MinkowskiSum((P1, P2), scale=scale).support(Y),
                               scale * pair.support(Y), rtol=1e-12)


@settings(max_examples=30)
@given(seed=seeds, a=st.floats(0.01, 0.3), b=st.floats(0.01, 0.3))
def test_pontryagin_difference_plus_subtrahend_is_inside(seed: int, a: float, b: float) -> None:
    rng = np.random.default_rng(seed)
    P = random_polygon(rng)
    S = Box([-a, -b / 2], [a / 2, b])
    D = pontryagin_difference(P, S)
    assume(not D.is_empty())
    D = remove_redundancy(D)
    # on P's rows: h(P ⊖ S, a_i) + h(S, a_i) ≤ b_i
    assert np.all(D.support(P.A) + S.support(P.A) <= P.b + 1e-9)
    # on points: x + s ∈ P for x ∈ P ⊖ S and s a vertex of S
    X = convex_combinations(D.vertices(), 100, rng)
    pts = (X[:, None, :] + S.vertices()[None, :, :]).reshape(-1, 2)
    assert np.all(P.contains(pts, tol=1e-9))


@settings(max_examples=30)
@given(seed=seeds, extra=st.integers(1, 8))
def test_remove_redundancy_preserves_the_set(seed: int, extra: int) -> None:
    rng = np.random.default_rng(seed)
    P = random_polygon(rng)
    # extra rows: random directions at offsets in [0.5, 1.5] × the support (some cut,
    # some are implied), plus scaled duplicates of existing rows
    Y = rng.normal(size=(extra, 2))
    off = P.support(Y) * rng.uniform(0.5, 1.5, extra)
    dup = rng.integers(0, P.n_facets, size=2)
    A = np.vstack([P.A, Y, 3.0 * P.A[dup]])
    b = np.concatenate([P.b, off, 3.0 * P.b[dup]])
    full = HPolytope(A, b)
    small = remove_redundancy(full)
    assert small.n_facets <= A.shape[0] - 2
    D = rng.normal(size=(60, 2))
    np.testing.assert_allclose(small.support(D), full.support(D), rtol=1e-8, atol=1e-9)
    # and nothing left is redundant: dropping any kept row changes the set
    for i in range(small.n_facets):
        keep = np.arange(small.n_facets) != i
        rest = HPolytope(small.A[keep], small.b[keep])
        r = rest.lp().maximize(small.A[i])
        assert (not r.ok) or r.value > small.b[i] + 1e-9
