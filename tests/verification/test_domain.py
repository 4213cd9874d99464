"""Effective domains C_N = {x : ∃ d, G_p x + G d ≤ h} on projections derivable by hand."""

from __future__ import annotations

import numpy as np
import pytest

from umpc_cli.core.verification.domain import _area, _Projection, effective_domain, exact_polygon
from umpc_cli.errors import SolverError


def _hexagon_problem() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|x₁ − d| ≤ 1, |x₂ − d| ≤ 1, |d| ≤ 2. A d exists iff max(x)−1 ≤ min(x)+1,
    max(x) − 1 ≤ 2 and min(x) + 1 ≥ −2: C = [−3, 3]² ∩ {|x₁ − x₂| ≤ 2}, the hexagon
    (3,3), (1,3), (−3,−1), (−3,−3), (−1,−3), (3,1) of area 36 − 2·8 = 20."""
    G_p = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1], [0, 0], [0, 0]])
    G = np.array([[-1.0], [1], [-1], [1], [1], [-1]])
    h = np.array([1.0, 1, 1, 1, 2, 2])
    return G_p, G, h


HEXAGON = {(3, 3), (1, 3), (-3, -1), (-3, -3), (-1, -3), (3, 1)}


def test_hexagon_projection_is_exact() -> None:
    D = effective_domain(*_hexagon_problem())
    np.testing.assert_array_equal(D.directions, np.vstack([np.eye(2), -np.eye(2)]))
    np.testing.assert_allclose(D.support, [3, 3, 3, 3], atol=1e-9)
    assert {tuple(np.round(v, 9)) for v in D.vertices} == HEXAGON
    assert len(D.vertices) == 6
    assert D.area == pytest.approx(20.0, abs=1e-9)
    # counter-clockwise: every consecutive cross product is positive
    V = D.vertices
    e = np.roll(V, -1, axis=0) - V
    assert np.all(e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
                  > 0)
    assert D.lps == 4 + 8 + 6  # ±e_i, the 8 starting directions, one check per edge


def test_a_polygon_the_eight_start_directions_miss_is_refined() -> None:
    """A thin triangle (0,0), (10,1), (10,1.2) (no d): the 8 compass directions find its
    3 vertices only if the edge checks add what they miss; the area is ½·10·0.2 = 1."""
    V = np.array([[0.0, 0.0], [10.0, 1.0], [10.0, 1.2]])
    # H-representation of the triangle: a_iᵀ x ≤ b_i through consecutive vertices
    A, b = [], []
    c = V.mean(axis=0)
    for i in range(3):
        p, q = V[i], V[(i + 1) % 3]
        a = np.array([q[1] - p[1], p[0] - q[0]])
        if a @ (c - p) > 0:
            a = -a
        A.append(a)
        b.append(a @ p)
    D = effective_domain(np.array(A), np.zeros((3, 0)), np.array(b))
    assert {tuple(np.round(v, 9)) for v in D.vertices} == {(0, 0), (10, 1), (10, 1.2)}
    assert D.area == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(D.support, [10, 1.2, 0, 0], atol=1e-9)


def test_refinement_adds_a_vertex_a_coarse_start_misses() -> None:
    """A regular 16-gon: the 8 start directions find 8 of its vertices (or fewer), every
    other vertex is found by an edge check (the outward normal of a chord)."""
    t = 2 * np.pi * (np.arange(16) + 0.5) / 16
    V = np.column_stack([np.cos(t), np.sin(t)])
    A = np.column_stack([np.cos(2 * np.pi * np.arange(16) / 16),
                         np.sin(2 * np.pi * np.arange(16) / 16)])
    D = effective_domain(A, np.zeros((16, 0)), np.full(16, np.cos(np.pi / 16)))
    assert len(D.vertices) == 16  # the unit-radius vertices at angles (i + ½)·2π/16
    assert {tuple(np.round(v, 9)) for v in D.vertices} == {tuple(np.round(v, 9)) for v in V}
    # LPs: 4 (±e_i) + 8 start directions (an octagon) + 8 that each add a missed vertex
    # + 16 that confirm an edge, each edge once
    assert D.lps == 4 + 8 + 8 + 16
    assert D.area == pytest.approx(0.5 * 16 * np.sin(2 * np.pi / 16), rel=1e-9)


def test_a_tiny_polygon_is_refined_too() -> None:
    """The same 16-gon at radius 10⁻⁶: a chord misses its vertex by 10⁻⁶(1 − cos(π/16)) ≈
    2·10⁻⁸, above the tolerance 10⁻⁹, so all 16 vertices are found (unit normals)."""
    A = np.column_stack([np.cos(2 * np.pi * np.arange(16) / 16),
                         np.sin(2 * np.pi * np.arange(16) / 16)])
    D = effective_domain(A, np.zeros((16, 0)), np.full(16, 1e-6 * np.cos(np.pi / 16)))
    assert len(D.vertices) == 16
    assert D.area == pytest.approx(1e-12 * 0.5 * 16 * np.sin(2 * np.pi / 16), rel=1e-6)


def test_an_off_centre_polygon_is_ordered_counter_clockwise() -> None:
    """The hexagon, written by its facets (|x_i| ≤ 3, |x₁ − x₂| ≤ 2, no d), moved to (10, 5):
    same area and shape, vertices in counter-clockwise order around its own centre."""
    A = np.array([[1.0, 0], [0, 1], [-1, 0], [0, -1], [1, -1], [-1, 1]])
    b = np.array([3.0, 3, 3, 3, 2, 2]) + A @ np.array([10.0, 5.0])
    D = effective_domain(A, np.zeros((6, 0)), b)
    assert {tuple(np.round(v - [10, 5], 9)) for v in D.vertices} == HEXAGON
    assert D.area == pytest.approx(20.0, abs=1e-9)
    V = D.vertices
    e = np.roll(V, -1, axis=0) - V
    f = np.roll(e, -1, axis=0)
    assert np.all(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0] > 0)


def test_higher_dimension_gives_the_support_only() -> None:
    """n = 3, x = d + v with |v_i| ≤ 1 and |d| ≤ 1 (d ∈ ℝ³): C = [−2, 2]³."""
    G_p = np.vstack([np.eye(3), -np.eye(3), np.zeros((6, 3))])
    G = np.vstack([-np.eye(3), np.eye(3), np.eye(3), -np.eye(3)])
    D = effective_domain(G_p, G, np.ones(12))
    np.testing.assert_allclose(D.support, np.full(6, 2.0), atol=1e-9)
    assert D.vertices is None and D.area is None and D.lps == 6
    np.testing.assert_array_equal(D.directions, np.vstack([np.eye(3), -np.eye(3)]))


def test_unbounded_domain_is_a_solver_error() -> None:
    with pytest.raises(SolverError, match="effective domain"):
        effective_domain(np.array([[1.0, 0]]), np.zeros((1, 0)), np.array([1.0]))


def test_lp_budget_exhausted_is_a_solver_error() -> None:
    """The 16-gon needs more than the 8 start LPs plus one refinement."""
    A = np.column_stack([np.cos(2 * np.pi * np.arange(16) / 16),
                         np.sin(2 * np.pi * np.arange(16) / 16)])
    proj = _Projection(A, np.zeros((16, 0)), np.full(16, np.cos(np.pi / 16)))
    with pytest.raises(SolverError, match="not exact after 10 LPs"):
        exact_polygon(proj, max_lps=10)


def test_area_is_the_shoelace_formula() -> None:
    assert _area(np.array([[0.0, 0], [2, 0], [2, 3], [0, 3]])) == 6.0
    assert _area(np.array([[0.0, 0], [0, 3], [2, 3], [2, 0]])) == 6.0  # clockwise too
