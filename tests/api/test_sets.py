"""``umpc.sets``: each operation against an independent computation (vertices, sampled
points, support functions), and the invariant sets with their certificates."""

from __future__ import annotations

import numpy as np
import pytest

from umpc import errors, sets

RNG = np.random.default_rng(7)
DIRS = np.column_stack([np.cos(t := np.linspace(0, 2 * np.pi, 64, endpoint=False)),
                        np.sin(t)])
A_K = np.array([[0.5, 0.2], [-0.1, 0.6]])


def test_h_and_v_representations_agree() -> None:
    V = RNG.normal(size=(12, 2))
    P = sets.Polytope.from_vertices(V)
    H = sets.Polytope(P.A, P.b)
    np.testing.assert_allclose(P.support(DIRS), H.support(DIRS), atol=1e-9)
    assert bool(H.contains(V).all())
    assert P.contains(V.mean(axis=0)) is True
    assert not bool(H.contains(V.max(axis=0) + 1.0))
    np.testing.assert_allclose(P.volume(), H.volume(), rtol=1e-9)


def test_minkowski_sum_implicit_and_explicit() -> None:
    X, W = sets.Box([-1, -2], [1, 2]), sets.Polytope.from_vertices([[0, 0], [1, 0], [0, 1]])
    implicit = X + W
    explicit = X.minkowski_sum(W, explicit=True)
    np.testing.assert_allclose(implicit.support(DIRS), explicit.support(DIRS), atol=1e-9)
    np.testing.assert_allclose(explicit.volume(), 8 + 0.5 + 2 + 4, rtol=1e-9)  # box+tri+sides
    E = sets.Ellipsoid(np.diag([4.0, 1.0]))
    np.testing.assert_allclose((X + E).support(DIRS), X.support(DIRS) + E.support(DIRS))
    assert not (X + E).is_polytopic
    outer = (X + E).outer_polytope(DIRS)
    assert bool(outer.contains(np.array([[3.0, 0.0], [1.0, 3.0]]), tol=1e-9).all())


def test_pontryagin_difference_and_intersection() -> None:
    X = sets.Polytope.from_vertices(RNG.normal(size=(10, 2)) * 3)
    S = sets.Ball(0.3, dim=2, norm=1)
    D = X - S
    back = D.minkowski_sum(S, explicit=True)  # (X ⊖ S) ⊕ S ⊆ X
    assert np.all(back.support(X.A) <= X.b + 1e-9)
    Q = X & sets.Box([-0.5, -0.5], [0.5, 0.5])
    pts = RNG.uniform(-3, 3, size=(2000, 2))
    np.testing.assert_array_equal(Q.contains(pts), X.contains(pts) & (np.abs(pts) <= 0.5).all(1))


def test_minimal_affine_map_and_volume() -> None:
    P = sets.Polytope([[1, 0], [0, 1], [-1, 0], [0, -1], [1, 1], [2, 0]], [1, 1, 1, 1, 5, 9])
    M = P.minimal()
    assert M.A.shape[0] == 4 and np.isclose(M.volume(), 4.0)
    T = np.array([[2.0, 1.0], [0.0, 1.0]])
    img = P.affine_map(T, [1.0, 0.0])
    assert isinstance(img, sets.Polytope) and np.isclose(img.volume(), 4.0 * 2.0)
    np.testing.assert_allclose(img.support(DIRS), P.support(DIRS @ T) + DIRS @ [1.0, 0.0],
                               atol=1e-9)
    flat = P.affine_map([[1.0, 1.0]])  # a 1-D image: implicit, by support functions
    assert np.isclose(flat.support([1.0]), 2.0)
    with pytest.raises(errors.BadInputError):
        P.affine_map(np.eye(3))


def test_balls_and_ellipsoids() -> None:
    for norm in (1, 2, np.inf):
        B = sets.Ball(2.0, [1.0, -1.0], norm=norm)
        y = RNG.normal(size=(50, 2))
        pts = B.core.center + y / np.linalg.norm(y, ord=norm, axis=1)[:, None] * 2.0
        c = B.core.center
        assert bool(B.contains(pts).all()) and not bool(B.contains(c + (pts - c) * 1.01).any())
        assert np.all(pts @ DIRS.T <= B.support(DIRS) + 1e-9)
    E = sets.Ellipsoid([[2.0, 0.5], [0.5, 1.0]], [1.0, 0.0], radius=0.5)
    assert np.isclose(E.volume(), np.pi * 0.25 * np.sqrt(1.75))
    assert E.contains([1.0, 0.0]) is True
    with pytest.raises(errors.BadInputError):
        sets.Ellipsoid([[1.0, 2.0], [2.0, 1.0]])


def test_plot_draws_2d_sets() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    sets.Box([-1, -1], [1, 1]).plot(ax, color="C0")
    sets.Ellipsoid(np.eye(2)).plot(ax)
    assert len(ax.patches) == 2
    plt.close(fig)
    with pytest.raises(errors.BadInputError):
        sets.Box([0, 0, 0], [1, 1, 1]).plot(ax)


def test_invariant_sets_carry_their_certificates() -> None:
    X = sets.Box([-1, -1], [1, 1])
    W = sets.Box([-0.05, -0.05], [0.05, 0.05])
    r = sets.max_rpi(A_K, X, W)
    assert r.certificate.ok and r.epsilon == 0.0 and r.iterations >= 1
    V = r.set.vertices()  # A_K Ω ⊕ W ⊆ Ω, checked on vertices
    nxt = (V @ A_K.T)[:, None, :] + W.vertices()[None, :, :]
    assert bool(r.set.contains(nxt.reshape(-1, 2), tol=1e-9).all())
    assert r.set.is_subset_of(X)
    m = sets.mrpi_outer(A_K, W, eps=1e-5)
    assert m.certificate.ok and 0 < m.epsilon <= 1e-5
    gap = m.set.support(DIRS) - m.implicit.support(DIRS)
    assert np.all(gap >= -1e-9) and np.all(gap <= m.epsilon * np.abs(DIRS).sum(axis=1) + 1e-9)
    assert m.set.is_subset_of(r.set)
    pi = sets.max_pi(A_K, X)
    assert pi.certificate.ok and r.set.is_subset_of(pi.set)


def test_certify_rpi_refuses_a_set_that_is_not_invariant() -> None:
    W = sets.Box([-0.5, -0.5], [0.5, 0.5])
    small = sets.Box([-0.1, -0.1], [0.1, 0.1])
    cert = sets.certify_rpi(A_K, small, W)
    assert not cert.ok and cert.worst < 0
    with pytest.raises(errors.EmptySetError):
        sets.max_rpi(A_K, small, W)
