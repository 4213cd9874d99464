"""Support functions and polytope operations against closed forms (Remark 3.2,
(3.21)–(3.22)) and hand-checkable polytopes."""

from __future__ import annotations

import numpy as np
import pytest

from umpc_cli.core.sets.basic import (
    Box,
    Ellipsoid,
    LinearImage,
    MinkowskiSum,
    NormBall,
    VPolytope,
    reachable_set,
)
from umpc_cli.core.sets.ops import (
    inclusion_margins,
    intersect,
    is_subset,
    pontryagin_difference,
    preimage,
)
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope, remove_redundancy
from umpc_cli.errors import EmptySetError

RNG_SEED = 20240601


@pytest.fixture
def Y2() -> np.ndarray:
    return np.random.default_rng(RNG_SEED).normal(size=(50, 2))


def square(r: float = 1.0) -> HPolytope:
    return HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.full(4, r))


# --- closed-form supports ----------------------------------------------------------------


def test_box_support(Y2: np.ndarray) -> None:
    B = Box([-1.0, 0.5], [2.0, 3.0])
    # h = Σ max(y_i l_i, y_i u_i): for y = (1, −1): 2 − 0.5
    assert B.support_one(np.array([1.0, -1.0])) == pytest.approx(1.5)
    expected = np.array([max(y[0] * -1, y[0] * 2) + max(y[1] * 0.5, y[1] * 3) for y in Y2])
    np.testing.assert_allclose(B.support(Y2), expected)
    np.testing.assert_allclose(B.to_hpolytope().support(Y2), expected, atol=1e-9)
    np.testing.assert_allclose(VPolytope(B.vertices()).support(Y2), expected)


@pytest.mark.parametrize(("p", "q"), [(1, np.inf), (2, 2), (np.inf, 1), (3, 1.5)])
def test_norm_ball_support_is_dual_norm(p: float, q: float, Y2: np.ndarray) -> None:
    c = np.array([0.3, -0.7])
    ball = NormBall(p, 2.0, c)
    assert ball.dual_norm == q
    expected = Y2 @ c + 2.0 * np.linalg.norm(Y2, ord=q, axis=1)
    np.testing.assert_allclose(ball.support(Y2), expected)
    # the maximizer of yᵀx on the unit p-ball, x* = sign(y)|y|^(q−1)/‖y‖_q^(q−1) for
    # 1 < p < ∞, attains the value: an independent check of Hölder's equality
    if np.isfinite(p) and p > 1:
        y = Y2[0]
        x_star = np.sign(y) * np.abs(y) ** (q - 1) / np.linalg.norm(y, q) ** (q - 1)
        assert np.linalg.norm(x_star, p) == pytest.approx(1.0)
        assert c @ y + 2.0 * y @ x_star == pytest.approx(ball.support_one(y))


@pytest.mark.parametrize("p", [1, np.inf])
def test_polytopic_norm_balls_have_matching_h_and_v_representations(
        p: float, Y2: np.ndarray) -> None:
    ball = NormBall(p, 0.5, np.array([1.0, 2.0]))
    assert ball.is_polytopic
    np.testing.assert_allclose(ball.to_hpolytope().support(Y2), ball.support(Y2), atol=1e-9)
    np.testing.assert_allclose(VPolytope(ball.vertices()).support(Y2), ball.support(Y2))


def test_two_norm_ball_is_not_polytopic() -> None:
    ball = NormBall(2, 1.0, np.zeros(3))
    assert not ball.is_polytopic
    with pytest.raises(NotImplementedError):
        ball.to_hpolytope()


def test_ellipsoid_support(Y2: np.ndarray) -> None:
    M = np.array([[4.0, 1.0], [1.0, 2.0]])
    c = np.array([1.0, -1.0])
    E = Ellipsoid(M, c, radius=3.0)
    expected = Y2 @ c + 3.0 * np.sqrt(np.einsum("ki,ij,kj->k", Y2, M, Y2))
    np.testing.assert_allclose(E.support(Y2), expected)
    # axis-aligned check: M = diag(a², b²), r = 1 → h(E, e_1) = a
    assert Ellipsoid(np.diag([9.0, 4.0]), np.zeros(2)).support_one(np.array([1.0, 0])) == 3.0
    # the maximizer c + r M y / √(yᵀMy) lies on the boundary
    y = Y2[0]
    x = c + 3.0 * M @ y / np.sqrt(y @ M @ y)
    assert (x - c) @ np.linalg.solve(M, x - c) == pytest.approx(9.0)
    assert y @ x == pytest.approx(E.support_one(y))


def test_vpolytope_support_is_max_over_vertices(Y2: np.ndarray) -> None:
    V = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [0.5, 0.2]])  # last one interior
    P = VPolytope(V)
    np.testing.assert_allclose(P.support(Y2), (Y2 @ V.T).max(axis=1))
    H = P.to_hpolytope()
    assert H.n_facets == 3
    np.testing.assert_allclose(H.support(Y2), P.support(Y2), atol=1e-9)


def test_hpolytope_support_equals_box_closed_form(Y2: np.ndarray) -> None:
    B = Box([-3.0, -1.0], [1.0, 2.0])
    P = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), [1.0, 2.0, 3.0, 1.0])
    np.testing.assert_allclose(P.support(Y2), B.support(Y2), atol=1e-9)


def test_linear_image_support_is_3_22(Y2: np.ndarray) -> None:
    M = np.array([[1.0, 2.0], [0.0, -1.0], [3.0, 1.0]])  # ℝ² → ℝ³
    B = Box([-1.0, -0.5], [1.0, 0.5])
    img = LinearImage(M, B)
    assert img.dim == 3
    Y3 = np.random.default_rng(1).normal(size=(20, 3))
    np.testing.assert_allclose(img.support(Y3), B.support(Y3 @ M))
    # independent: the image of a polytope is the hull of the images of its vertices
    np.testing.assert_allclose(img.support(Y3), VPolytope(B.vertices() @ M.T).support(Y3))


def test_minkowski_sum_support_is_3_21(Y2: np.ndarray) -> None:
    B1, B2 = Box([-1.0, 0.0], [1.0, 2.0]), Box([0.0, -0.5], [0.5, 0.5])
    S = MinkowskiSum((B1, B2))
    # the sum of two boxes is the box of summed bounds
    np.testing.assert_allclose(S.support(Y2), Box([-1.0, -0.5], [1.5, 2.5]).support(Y2))
    E = Ellipsoid(np.eye(2), np.zeros(2))
    np.testing.assert_allclose(MinkowskiSum((B1, E), scale=2.0).support(Y2),
                               2.0 * (B1.support(Y2) + np.linalg.norm(Y2, axis=1)))
    with pytest.raises(ValueError, match="different dimensions"):
        MinkowskiSum((B1, Box([0.0], [1.0])))


def test_reachable_set_is_3_11() -> None:
    A_K = np.array([[0.5, 0.2], [0.0, 0.3]])
    W = Box([-0.1, -0.2], [0.1, 0.2])
    assert reachable_set(A_K, W, 0) is None
    y = np.array([[1.0, -2.0]])
    S3 = reachable_set(A_K, W, 3)
    expected = sum(W.support(y @ np.linalg.matrix_power(A_K, j)) for j in range(3))
    np.testing.assert_allclose(S3.support(y), expected)


def test_contains_origin_in_interior() -> None:
    assert Box([-1.0, -1.0], [1.0, 1.0]).contains_origin_in_interior()
    assert not Box([0.05, 0.05], [0.1, 0.1]).contains_origin_in_interior()
    assert not Box([0.0, -1.0], [1.0, 1.0]).contains_origin_in_interior()  # on the boundary


# --- H-polytope operations -----------------------------------------------------------------


def test_remove_redundancy_square_with_duplicate_and_implied_rows() -> None:
    A = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1],
                  [2.0, 0],        # duplicate of row 0 after scaling (2x ≤ 2)
                  [1.0, 1.0],      # implied: x + y ≤ 3 holds on the square (max 2)
                  [0.0, 0.0]])     # zero row with b ≥ 0
    b = np.array([1.0, 1, 1, 1, 2.0, 3.0, 0.5])
    P = remove_redundancy(HPolytope(A, b))
    assert P.n_facets == 4
    rows = {tuple(np.round(r / bi, 9)) for r, bi in zip(P.A, P.b, strict=True)}
    assert rows == {(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)}


def test_remove_redundancy_keeps_a_cutting_row() -> None:
    A = np.vstack([np.eye(2), -np.eye(2), [[1.0, 1.0]]])
    b = np.array([1.0, 1, 1, 1, 1.5])  # x + y ≤ 1.5 cuts the corner (1, 1)
    assert remove_redundancy(HPolytope(A, b)).n_facets == 5


def test_remove_redundancy_of_empty_set_raises() -> None:
    with pytest.raises(EmptySetError):
        remove_redundancy(HPolytope(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([-1.0, 1.0])))
    with pytest.raises(EmptySetError):
        remove_redundancy(HPolytope(np.array([[1.0], [-1.0], [1.0]]), np.array([-1.0, -1.0, 5])))


def test_pontryagin_difference_of_boxes() -> None:
    # [−2, 2]² ⊖ ([−0.5, 0.5] × [−0.25, 0.25]) = [−1.5, 1.5] × [−1.75, 1.75]
    P = square(2.0)
    S = Box([-0.5, -0.25], [0.5, 0.25])
    D = pontryagin_difference(P, S)
    np.testing.assert_allclose(D.b, [1.5, 1.75, 1.5, 1.75])
    # asymmetric subtrahend: [0, 1] × [0, 0]: x + s ≤ 2 ∀ s ∈ [0, 1] → x ≤ 1; x ≥ −2
    D2 = pontryagin_difference(P, Box([0.0, 0.0], [1.0, 0.0]))
    np.testing.assert_allclose(D2.b, [1.0, 2.0, 2.0, 2.0])


def test_inclusion_preimage_intersect() -> None:
    P = square(1.0)
    assert is_subset(Box([-0.5, -1.0], [1.0, 0.5]), P)
    assert not is_subset(Box([-0.5, -1.0], [1.1, 0.5]), P)
    np.testing.assert_allclose(inclusion_margins(Box([-0.5, -1.0], [1.0, 0.5]), P),
                               [0.0, 0.5, 0.5, 0.0])
    M = np.diag([2.0, 0.5])
    Q = preimage(P, M)  # {x : Mx ∈ P} = [−0.5, 0.5] × [−2, 2]
    np.testing.assert_allclose(Q.support(np.vstack([np.eye(2), -np.eye(2)])), [0.5, 2, 0.5, 2])
    I = intersect(P, HPolytope([[1.0, 1.0]], [0.0]))
    assert I.n_facets == 5
    assert I.support_one(np.array([1.0, 1.0])) == pytest.approx(0.0, abs=1e-9)


def test_vertices_volume_chebyshev() -> None:
    P = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), [3.0, 3.0, 1.0, 1.0])  # [−1, 3]²
    V = P.vertices()
    assert {tuple(np.round(v, 9)) for v in V} == {(-1, -1), (-1, 3), (3, -1), (3, 3)}
    assert P.volume() == pytest.approx(16.0)
    c, r = P.chebyshev_ball()
    np.testing.assert_allclose(c, [1.0, 1.0], atol=1e-9)
    assert r == pytest.approx(2.0)
    tri = HPolytope([[-1.0, 0], [0, -1.0], [1.0, 1.0]], [0.0, 0.0, 1.0])  # unit simplex
    assert tri.volume() == pytest.approx(0.5)
    # inradius of the right triangle with legs 1: (a + b − c)/2 = (2 − √2)/2
    assert tri.chebyshev_ball()[1] == pytest.approx((2 - np.sqrt(2)) / 2)
    seg = HPolytope([[1.0], [-1.0]], [2.0, 1.0])
    np.testing.assert_allclose(seg.vertices().ravel(), [-1.0, 2.0])


def test_empty_bounded_contains_margin() -> None:
    P = square(1.0)
    assert not P.is_empty() and P.is_bounded()
    assert HPolytope([[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0]).is_empty()
    assert not HPolytope([[1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0]).is_bounded()  # a strip
    with pytest.raises(EmptySetError):
        HPolytope([[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0]).chebyshev_ball()
    X = np.array([[0.0, 0.0], [1.0, 1.0], [1.5, 0.0]])
    np.testing.assert_array_equal(P.contains(X), [True, True, False])
    np.testing.assert_allclose(P.margin(X), [-1.0, 0.0, 0.5])
    assert P.contains(np.array([1.0 + 1e-9, 0.0]), tol=1e-8)


def test_hull_to_hpolytope_drops_interior_points() -> None:
    rng = np.random.default_rng(3)
    V = np.vstack([[[-1, -1], [1, -1], [1, 1], [-1, 1]], rng.uniform(-0.9, 0.9, (30, 2))])
    P = hull_to_hpolytope(V)
    assert P.n_facets == 4
    assert P.volume() == pytest.approx(4.0)


def test_hpolytope_shape_mismatch() -> None:
    with pytest.raises(ValueError, match="rows"):
        HPolytope(np.eye(2), np.ones(3))
