"""Invariant sets: maximal RPI (Assumption 3.3), ε-outer mRPI (Raković et al. 2005) and
the RPI certificate, on cases whose answer can be derived by hand."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from umpc_cli.core.sets.basic import Box, LinearImage, NormBall, reachable_set
from umpc_cli.core.sets.invariant import certify_rpi, max_pi, max_rpi, mrpi_outer
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import AssumptionError, EmptySetError, NotConvergedError

# Example 3.1: A_K = A + BK with the DARE gain (papers.md §2)
A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.5], [1.0]])
K_EX31 = np.array([[-0.6608532, -1.32605933]])
A_K_EX31 = A + B @ K_EX31
W_EX31 = Box([-0.1, -0.1], [0.1, 0.1])


def box(lo: list[float], up: list[float]) -> HPolytope:
    return Box(lo, up).to_hpolytope()


def same_set(P: HPolytope, Q: HPolytope, count: int = 72, inner: float = 0.0) -> None:
    """P = Q, or (``inner`` > 0) P ⊆ Q with support functions within ``inner``."""
    t = 2 * np.pi * np.arange(count) / count
    D = np.column_stack([np.cos(t), np.sin(t)])
    if inner == 0.0:
        np.testing.assert_allclose(P.support(D), Q.support(D), atol=1e-8)
        return
    gap = Q.support(D) - P.support(D)
    assert gap.min() >= -1e-8 and gap.max() <= inner, (gap.min(), gap.max())


def strictly_certified(res, A_K, W) -> None:  # noqa: ANN001
    """max_rpi's own certificate (weak-duality bounds, the iteration's multipliers as
    hints) is ≥ 0 (no tol) and never above the fresh one's margins (both are lower
    bounds of the true margins; the fresh LPs' are the tight ones)."""
    cert = certify_rpi(A_K, res.set, W)
    assert np.all(res.certificate.margins <= cert.margins + 1e-12)
    assert res.certificate.worst >= 0.0 and cert.worst >= 0.0


# --- maximal RPI ----------------------------------------------------------------------------


@pytest.mark.parametrize("w", [0.1, 0.45])
def test_max_rpi_diagonal_contraction_in_a_box(w: float) -> None:
    """A_K = ½I, X_0 = [−1, 1]², W = [−w, w]².  Step l of the iteration adds
    |x_i| ≤ 2ˡ(1 − w Σ_{t<l} 2⁻ᵗ) = 2ˡ(1 − 2w) + 2w, which is ≥ 1 for all l iff w ≤ ½:
    every new row is redundant, so X_f = X_0 after one step (X_0 is itself RPI:
    ½ + w ≤ 1). The series shrinks nothing here; see the next test for w > ½."""
    res = max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-w, -w], [w, w]))
    assert res.iterations == 1
    assert res.set.n_facets == 4
    same_set(res.set, box([-1, -1], [1, 1]))


def test_max_rpi_zero_margin_is_not_strictly_certified() -> None:
    """w = ½: X_0 is RPI with margin exactly 0 (½ + ½ = 1) and X_O = X_0. No set has a
    positive margin, so the strictly certified iteration reports it empty."""
    with pytest.raises(EmptySetError, match="X_O"):
        max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-0.5, -0.5], [0.5, 0.5]))


def test_max_rpi_empty_when_mrpi_leaves_x0() -> None:
    """Same system with w = 0.6: X_O = [−1.2, 1.2]² ⊄ X_0. The bounds 2ˡ(1 − 2w) + 2w are
    1, 0.8, 0.4, −0.4: the right-hand side turns negative at l = 3 → EmptySetError."""
    with pytest.raises(EmptySetError, match="X_O") as exc:
        max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-0.6, -0.6], [0.6, 0.6]))
    assert exc.value.check == "X_O ⊆ X_0"
    assert "after 3 step(s)" in exc.value.message


def test_max_rpi_nilpotent_shift_known_answer() -> None:
    """x₁⁺ = x₂ + w₁, x₂⁺ = w₂ with |w| ≤ 0.1, X_0 = {|x₁| ≤ 1, |x₂| ≤ 10}.
    Step 1 adds |x₂| ≤ 1 − 0.1 = 0.9 (and |0| ≤ 9.9); A_K² = 0 so step 2 adds only
    0 ≤ 1 − 0.2: X_f = [−1, 1] × [−0.9, 0.9], determined at step 2."""
    A_K = np.array([[0.0, 1.0], [0.0, 0.0]])
    res = max_rpi(A_K, box([-1, -10], [1, 10]), W_EX31)
    assert res.iterations == 2
    assert res.set.n_facets == 4
    # exact margins 0 come out as −1e-17 in floating point: the rerun tightens by δ = 2e-6
    # per step, so the set is the hand answer shrunk by at most 2δ per facet
    assert res.tightened == pytest.approx(2 * 1e-7 * 10)  # δ = 2 τ max(1, max|h|)
    same_set(res.set, box([-1, -0.9], [1, 0.9]), inner=2 * res.tightened)
    strictly_certified(res, A_K, W_EX31)


def test_max_rpi_matches_the_long_intersection() -> None:
    """X_f equals ⋂_{l≤L} {x : H A_Kˡ x ≤ h − Σ_{t<l} h(W, (A_Kᵗ)ᵀHᵀ)} for large L, computed
    without any redundancy test (an independent construction, Example 3.1)."""
    Y_rows = np.array([[0.01, 0], [-0.01, 0], [0, 0.01], [0, -0.01], [0, 0.5]])
    X0 = HPolytope(np.vstack([Y_rows, K_EX31, -K_EX31]), np.ones(7))
    res = max_rpi(A_K_EX31, X0, W_EX31)
    rows, rhs, M, shift = [], [], np.eye(2), np.zeros(7)
    for _ in range(40):
        rows.append(X0.A @ M)
        rhs.append(X0.b - shift)
        shift = shift + W_EX31.support(X0.A @ M)
        M = M @ A_K_EX31
    exact = HPolytope(np.vstack(rows), np.concatenate(rhs))
    # rows as small as 0.01: a right-hand side smaller by j·δ moves a facet by 100·j·δ
    same_set(res.set, exact, inner=100 * res.iterations * res.tightened + 1e-8)
    strictly_certified(res, A_K_EX31, W_EX31)


def test_max_pi_is_max_rpi_without_disturbance() -> None:
    A_K = np.array([[0.0, 1.0], [0.0, 0.0]])
    res = max_pi(A_K, box([-1, -10], [1, 10]))
    # x₂ must satisfy |x₂| ≤ 1 (next x₁); margin exactly 0, so δ-tightened (≤ 2 steps)
    same_set(res.set, box([-1, -1], [1, 1]), inner=2 * res.tightened + 1e-12)
    strictly_certified(res, A_K, None)


def test_max_rpi_not_converged_with_tiny_budget() -> None:
    Y_rows = np.array([[0.01, 0], [-0.01, 0], [0, 0.01], [0, -0.01], [0, 0.5]])
    X0 = HPolytope(np.vstack([Y_rows, K_EX31, -K_EX31]), np.ones(7))
    with pytest.raises(NotConvergedError, match="within 1 iterations"):
        max_rpi(A_K_EX31, X0, W_EX31, max_iter=1)


def test_max_rpi_not_converged_on_slow_unbounded_case() -> None:
    """A slowly contracting rotation and a strip X_0 = {|x₁| ≤ 1}: the iterates need
    many steps to close the set; a budget of 3 is not enough."""
    t = 0.3
    A_K = 0.98 * np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    strip = HPolytope([[1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0])
    with pytest.raises(NotConvergedError):
        max_rpi(A_K, strip, Box([-0.01, -0.01], [0.01, 0.01]), max_iter=3)


# --- ε-outer mRPI ----------------------------------------------------------------------------


@pytest.mark.parametrize("eps", [1e-2, 1e-4, 1e-6])
def test_mrpi_outer_rakovic_conditions(eps: float) -> None:
    res = mrpi_outer(A_K_EX31, W_EX31, eps)
    s, alpha = res.s, res.alpha
    Wp = W_EX31.to_hpolytope()
    E = np.vstack([np.eye(2), -np.eye(2)])

    def alpha_of(k: int) -> float:  # smallest α with A_Kᵏ W ⊆ α W
        return float(np.max(W_EX31.support(Wp.A @ np.linalg.matrix_power(A_K_EX31, k)) / Wp.b))

    def M_of(k: int) -> float:
        S = reachable_set(A_K_EX31, W_EX31, k)
        return float(S.support(E).max())

    assert alpha == pytest.approx(alpha_of(s), rel=1e-12)
    assert alpha <= eps / (eps + M_of(s))
    assert alpha_of(s - 1) > eps / (eps + M_of(s - 1))  # s is the smallest such
    assert res.epsilon <= eps
    assert res.epsilon == pytest.approx(alpha / (1 - alpha) * M_of(s))
    # F(α, s) = (1 − α)⁻¹ ⊕_{i<s} A_Kⁱ W ⊇ ⊕_{i<s} A_Kⁱ W, and ⊆ X_O ⊕ B∞(ε)
    t = 2 * np.pi * np.arange(90) / 90
    D = np.column_stack([np.cos(t), np.sin(t)])
    h_F = res.set.support(D)
    assert np.all(h_F >= reachable_set(A_K_EX31, W_EX31, s).support(D))
    h_XO = reachable_set(A_K_EX31, W_EX31, 200).support(D)  # X_O up to ~0.33²⁰⁰
    assert np.all(h_F <= h_XO + eps * np.abs(D).sum(axis=1) + 1e-15)
    assert np.all(h_F >= h_XO - 1e-12)  # an outer approximation


def test_mrpi_outer_explicit_polytope_is_rpi_and_tight() -> None:
    res = mrpi_outer(A_K_EX31, W_EX31, 1e-6)
    S = res.to_hpolytope()
    np.testing.assert_allclose(S.support(S.A), res.set.support(S.A), rtol=1e-9, atol=1e-12)
    assert certify_rpi(A_K_EX31, S, W_EX31).worst >= -1e-9
    assert 0 <= res.excess(S) < 1e-3


def test_mrpi_outer_of_a_box_contraction_is_the_geometric_series() -> None:
    """A_K = ½I, W = [−w, w]²: X_O = [−2w, 2w]²; with α = 2⁻ˢ the outer set is the box
    of half-width w(1 − 2⁻ˢ)/(1 − ½)/(1 − 2⁻ˢ) = 2w exactly."""
    w = 0.1
    res = mrpi_outer(0.5 * np.eye(2), Box([-w, -w], [w, w]), 1e-6)
    assert res.alpha == pytest.approx(0.5 ** res.s)
    np.testing.assert_allclose(res.set.support(np.vstack([np.eye(2), -np.eye(2)])),
                               np.full(4, 2 * w), rtol=1e-12)


def test_mrpi_outer_in_three_dimensions_via_vertices() -> None:
    A_K = np.diag([0.5, 0.2, -0.3])
    W = Box(-0.1 * np.ones(3), 0.1 * np.ones(3))
    res = mrpi_outer(A_K, W, 1e-4)
    S = res.to_hpolytope()
    assert certify_rpi(A_K, S, W).worst >= -1e-9
    D = np.random.default_rng(0).normal(size=(30, 3))
    np.testing.assert_allclose(S.support(D), res.set.support(D), rtol=1e-7, atol=1e-10)


def test_mrpi_outer_two_norm_ball() -> None:
    A_K = np.array([[0.5, 0.1], [0.0, 0.4]])
    W = NormBall(2, 1.0, np.zeros(2))
    res = mrpi_outer(A_K, W, 1e-4)
    assert res.alpha == pytest.approx(np.linalg.norm(np.linalg.matrix_power(A_K, res.s), 2))


def test_mrpi_outer_needs_origin_in_interior_of_w() -> None:
    with pytest.raises(AssumptionError, match="origin in its interior") as exc:
        mrpi_outer(A_K_EX31, Box([0.05, 0.05], [0.1, 0.1]), 1e-4)
    assert exc.value.check == "0 ∈ int W"


def test_mrpi_outer_not_converged() -> None:
    with pytest.raises(NotConvergedError):
        mrpi_outer(0.999 * np.eye(2), W_EX31, 1e-8, max_s=50)


# --- RPI certificate -------------------------------------------------------------------------


def test_certify_rpi_box_and_mutation() -> None:
    """Ω = [−1, 1]² is exactly RPI for A_K = ½I, W = [−½, ½]² (½ + ½ = 1): all margins 0.
    Shrinking b₀ to 0.9 gives margin 0.9 − ½·0.9 − ½ = −0.05 on that facet only."""
    A_K, W = 0.5 * np.eye(2), Box([-0.5, -0.5], [0.5, 0.5])
    Omega = box([-1, -1], [1, 1])
    np.testing.assert_allclose(certify_rpi(A_K, Omega, W).margins, 0.0, atol=1e-12)
    shrunk = HPolytope(Omega.A, np.array([0.9, 1.0, 1.0, 1.0]))
    cert = certify_rpi(A_K, shrunk, W)
    assert cert.worst == pytest.approx(-0.05)
    assert int(np.argmin(cert.margins)) == 0
    assert certify_rpi(A_K, Omega, None).worst == pytest.approx(0.5)


def test_certify_rpi_mutation_of_example_3_1_xf() -> None:
    """Each tight facet of X_f (margin ≈ 0: δ-tightened, margin ≥ 0 but < 1e-6), shrunk
    by 1 %, breaks the certificate."""
    Y_rows = np.array([[0.01, 0], [-0.01, 0], [0, 0.01], [0, -0.01], [0, 0.5]])
    X0 = HPolytope(np.vstack([Y_rows, K_EX31, -K_EX31]), np.ones(7))
    X_f = max_rpi(A_K_EX31, X0, W_EX31).set
    cert = certify_rpi(A_K_EX31, X_f, W_EX31)
    assert cert.worst >= 0.0
    tight = np.flatnonzero(cert.margins < 1e-6)
    assert tight.size > 0
    for i in tight:
        b = X_f.b.copy()
        b[i] *= 0.99
        assert certify_rpi(A_K_EX31, HPolytope(X_f.A, b), W_EX31).worst < -1e-4


# --- more dimensions, progress, unbounded X_0 ------------------------------------------------


def _sphere_directions(count: int, seed: int = 0) -> np.ndarray:
    D = np.random.default_rng(seed).normal(size=(count, 3))
    return D / np.linalg.norm(D, axis=1, keepdims=True)


def _long_intersection(A_K: np.ndarray, H: np.ndarray, h: np.ndarray, W: Box,
                       steps: int = 60) -> HPolytope:
    """⋂_{j<steps} {x : H A_Kʲ x ≤ h − Σ_{i<j} h(W, (H A_Kⁱ)ᵀ)}: the maximal RPI set of
    {H x ≤ h}, written out to ``steps`` (exact up to ρ(A_K)^steps)."""
    rows, rhs, M, shift = [], [], np.eye(A_K.shape[0]), np.zeros(h.size)
    for _ in range(steps):
        rows.append(H @ M)
        rhs.append(h - shift)
        shift = shift + W.support(H @ M)
        M = M @ A_K
    return HPolytope(np.vstack(rows), np.concatenate(rhs))


def test_max_rpi_3d_box_rows_implied_by_the_bounding_box() -> None:
    """A_K = ½I₃, X_0 = [−1, 1]³, W = [−0.1, 0.1]³: step 1's rows |x_i|/2 ≤ 0.9 are implied
    by X_0's bounding box (½ ≤ 0.9, no LP needed); X_f = X_0, RPI with margin
    1 − ½ − 0.1 = 0.4 (no tightening)."""
    W = Box(-0.1 * np.ones(3), 0.1 * np.ones(3))
    X0 = Box(-np.ones(3), np.ones(3)).to_hpolytope()
    res = max_rpi(0.5 * np.eye(3), X0, W)
    assert res.iterations == 1 and res.tightened == 0.0
    D = _sphere_directions(50)
    np.testing.assert_allclose(res.set.support(D), X0.support(D), atol=1e-9)
    np.testing.assert_allclose(res.certificate.margins, 0.4, atol=1e-9)


def test_max_rpi_3d_matches_the_long_intersection() -> None:
    """A 3-D case with a slanted facet (rows not implied by the bounding box): X_f equals
    the long intersection ⋂_{l≤L} {H A_Kˡ x ≤ h − Σ_{t<l} h(W, (A_Kᵗ)ᵀHᵀ)}."""
    A_K = np.array([[0.6, 0.3, 0.0], [-0.2, 0.5, 0.1], [0.0, 0.4, -0.3]])
    W = Box(-0.05 * np.ones(3), 0.05 * np.ones(3))
    H = np.vstack([np.eye(3), -np.eye(3), [[1.0, 1.0, 1.0]], [[1.0, -2.0, 0.5]]])
    h = np.array([1.0, 1, 1, 1, 1, 1, 1.2, 1.5])
    X0 = HPolytope(H, h)
    res = max_rpi(A_K, X0, W)
    assert res.iterations > 1  # the test has signal: X_f ≠ X_0
    exact = _long_intersection(A_K, H, h, W)
    D = _sphere_directions(200, seed=1)
    gap = exact.support(D) - res.set.support(D)
    assert gap.min() >= -1e-8  # X_f ⊆ the exact set
    assert gap.max() <= 10 * res.iterations * res.tightened + 1e-8  # and no smaller
    strictly_certified(res, A_K, W)


def test_max_rpi_3d_unbounded_x0_skips_the_bounding_box() -> None:
    """X_0 = {|x₁| ≤ 1, |x₂| ≤ 1} in ℝ³ (x₃ free: no bounding box), A_K = ½I₃, no W:
    X_f = X_0, each of step 1's 4 rows |x_i|/2 ≤ 1 found implied by an LP."""
    X0 = HPolytope(np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]), np.ones(4))
    res = max_pi(0.5 * np.eye(3), X0)
    assert res.iterations == 1 and res.set.n_facets == 4
    np.testing.assert_allclose(res.certificate.margins, 0.5, atol=1e-9)


def test_max_rpi_reports_each_iteration_to_progress() -> None:
    A_K = np.array([[0.0, 1.0], [0.0, 0.0]])
    seen: list[str] = []
    res = max_rpi(A_K, box([-1, -10], [1, 10]), W_EX31, name="Ω", progress=seen.append)
    # one pass: step 1 keeps a row, so the iteration is δ-tightened from step 1 on
    assert res.tightened > 0 and len(seen) == res.iterations
    assert seen[0] == "Ω: iteration 1 of at most 200, 4 rows"
    assert seen[1] == "Ω: iteration 2 of at most 200, 6 rows"  # |x₂| ≤ 0.9 kept


def test_max_rpi_empty_message_names_the_step_and_row() -> None:
    with pytest.raises(EmptySetError) as exc:
        max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-0.6, -0.6], [0.6, 0.6]),
                name="X_f")
    assert exc.value.message.startswith("X_f is empty: after 3 step(s) row ")
    # row coordinates: 1 − 0.6(1 + ½ + ¼) = −0.05 (the −0.4 above is 2³ times that)
    assert "right-hand side -0.05 < 0" in exc.value.message


def test_rpi_certificate_of_no_facets_is_zero() -> None:
    from umpc_cli.core.sets.invariant import RPICertificate

    assert RPICertificate(np.zeros(0)).worst == 0.0
    assert RPICertificate(np.array([0.3, -0.2, 0.1])).worst == -0.2


# --- ε-outer mRPI: other W, explicit sets of asymmetric and degenerate terms -----------------


def _contraction_by_directions(A_s: np.ndarray, W, count: int = 20000) -> float:  # noqa: ANN001
    """max_d h(A_s W, d)/h(W, d) over many unit directions: the smallest α with A_s W ⊆ α W
    (from below, up to the discretization)."""
    t = 2 * np.pi * np.arange(count) / count
    D = np.column_stack([np.cos(t), np.sin(t)])
    return float(np.max(W.support(D @ A_s) / W.support(D)))


def test_mrpi_outer_ellipsoid_contraction_factor() -> None:
    from umpc_cli.core.sets.basic import Ellipsoid

    A_K = np.array([[0.5, 0.3], [-0.1, 0.4]])
    W = Ellipsoid(np.array([[4.0, 1.0], [1.0, 0.5]]), np.zeros(2), radius=0.1)
    res = mrpi_outer(A_K, W, 1e-4)
    ref = _contraction_by_directions(np.linalg.matrix_power(A_K, res.s), W)
    assert ref - 1e-12 <= res.alpha <= ref * (1 + 1e-6)
    assert res.epsilon <= 1e-4


def test_mrpi_outer_rejects_an_off_centre_two_norm_ball() -> None:
    with pytest.raises(AssumptionError) as exc:
        mrpi_outer(0.5 * np.eye(2), NormBall(2, 1.0, np.array([0.1, 0.0])), 1e-3)
    assert exc.value.check == "W supported by mRPI"


def test_mrpi_outer_explicit_set_needs_a_polytopic_w() -> None:
    res = mrpi_outer(0.5 * np.eye(2), NormBall(2, 1.0, np.zeros(2)), 1e-3)
    with pytest.raises(AssumptionError, match="polytopic W") as exc:
        res.to_hpolytope()
    assert exc.value.check == "W polytopic"
    res3 = mrpi_outer(0.5 * np.eye(3), NormBall(2, 1.0, np.zeros(3)), 1e-3)
    with pytest.raises(AssumptionError, match="polytopic W") as exc:
        res3.to_hpolytope()
    assert exc.value.check == "W polytopic"


TRIANGLE = [[-0.1, -0.1], [0.2, -0.1], [-0.1, 0.15]]  # not centrally symmetric, 0 inside
WIDE = [[-0.1, -0.01], [0.5, -0.01], [0.6, 0.05], [-0.1, 0.05]]  # centroid far from 0
TALL = [[-0.01, -0.1], [0.02, -0.1], [0.02, 0.6], [-0.01, 0.5]]
# 0 inside, centroid far from it: the angular order around the centroid's reflections
# (−c₀, c₁), (c₀, −c₁) or (c₁, c₁) is not the cyclic order of the vertices
SKEWED = [[-0.442, 0.096], [-1.077, -0.541], [-0.303, -0.209], [0.203, 0.041]]


@pytest.mark.parametrize("A_K", [
    np.array([[0.5, 0.2], [0.0, -0.4]]),   # det < 0: odd powers reverse orientation
    np.array([[0.5, 1.0], [0.0, 0.0]]),    # singular: every A_Kⁱ W is a segment
    np.array([[0.6, -0.3], [0.3, 0.6]]),   # a contracting rotation
], ids=["reflecting", "singular", "rotating"])
@pytest.mark.parametrize("shape", [TRIANGLE, WIDE, TALL, SKEWED],
                         ids=["triangle", "wide", "tall", "skewed"])
def test_mrpi_outer_explicit_polytope_of_an_asymmetric_w_is_exact(A_K: np.ndarray,
                                                                  shape: list) -> None:
    """The explicit F(α, s) has the implicit set's support in every direction (up to the
    merging of near-parallel normals), so it is neither an inner nor a loose outer set.
    The quadrilaterals' vertices must be ordered around their own centre, not 0."""
    from umpc_cli.core.sets.basic import VPolytope

    W = VPolytope(np.array(shape))
    res = mrpi_outer(A_K, W, 1e-5)
    S = res.to_hpolytope()
    t = 2 * np.pi * np.arange(720) / 720
    D = np.column_stack([np.cos(t), np.sin(t)])
    gap = S.support(D) - res.set.support(D)
    assert gap.min() >= -1e-10  # S ⊇ F(α, s)
    assert gap.max() <= 1e-5    # and tight
    assert 0 <= res.excess(S) <= 1e-5


def test_unique_directions_merges_near_parallel_ones_across_the_cut() -> None:
    """Angles just below π and just above −π are the same direction: they merge."""
    from umpc_cli.core.sets.invariant import _unique_directions

    a = np.pi - 1e-4
    N = np.array([[np.cos(a), np.sin(a)], [np.cos(-a), np.sin(-a)], [1.0, 0.0], [0.0, 2.0],
                  [0.0, 1.0 + 1e-9]])
    U = _unique_directions(N)
    assert len(U) == 3
    np.testing.assert_allclose(np.linalg.norm(U, axis=1), 1.0)
    assert np.any(np.all(np.abs(U - [0.0, 1.0]) < 1e-12, axis=1))
    assert np.any(np.all(np.abs(U - [1.0, 0.0]) < 1e-12, axis=1))
    V = _unique_directions(np.array([[1.0, 0.0], [np.cos(2e-3), np.sin(2e-3)]]))
    assert len(V) == 2  # 2e-3 rad apart: kept


# --- budgets, names, the strictness rule ----------------------------------------------------

NILPOTENT = np.array([[0.0, 1.0], [0.0, 0.0]])


def test_max_rpi_budget_equal_to_the_iterations_needed_suffices() -> None:
    """The nilpotent case is determined at step 2: max_iter = 2 is enough, 1 is not."""
    res = max_rpi(NILPOTENT, box([-1, -10], [1, 10]), W_EX31, max_iter=2)
    assert res.iterations == 2
    with pytest.raises(NotConvergedError, match="within 1 iterations") as exc:
        max_rpi(NILPOTENT, box([-1, -10], [1, 10]), W_EX31, max_iter=1)
    assert exc.value.context == {"iterations": 1}
    with pytest.raises(NotConvergedError, match="Z_f: .* within 1 iterations"):
        max_pi(NILPOTENT, box([-1, -10], [1, 10]), max_iter=1)


def test_default_names_and_budget_in_messages() -> None:
    seen: list[str] = []
    max_pi(0.5 * np.eye(2), box([-1, -1], [1, 1]), progress=seen.append)
    assert seen == ["Z_f: iteration 1 of at most 200, 4 rows"]
    with pytest.raises(EmptySetError, match="^X_f is empty"):
        max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-0.6, -0.6], [0.6, 0.6]))


def test_progress_hears_the_rerun_of_an_x0_rpi_without_room() -> None:
    """X_0 found RPI at step 1 but with a margin (5·10⁻¹⁰·10) below the room: the only
    case iterated twice, and progress hears both passes."""
    seen: list[str] = []
    w = 10 - 5e-10
    with pytest.raises(EmptySetError):
        max_rpi(np.zeros((2, 2)), box([-10, -10], [10, 10]), Box([-w, -w], [w, w]),
                name="Ω", progress=seen.append)
    assert seen == ["Ω: iteration 1 of at most 200, 4 rows"] * 2


def test_one_pass_when_step_1_keeps_a_row() -> None:
    """Margin exactly 0 (a kept successor): δ-tightened from step 1 on, without a rerun —
    step 1's LPs serve the decision; the set is the hand answer shrunk by ≤ 2δ."""
    seen: list[str] = []
    res = max_rpi(NILPOTENT, box([-1, -10], [1, 10]), W_EX31, name="Ω", progress=seen.append)
    assert res.tightened > 0 and len(seen) == res.iterations == 2
    same_set(res.set, box([-1, -0.9], [1, 0.9]), inner=2 * res.tightened)


def test_max_rpi_empty_names_the_worst_row() -> None:
    """W = [−0.1, 0.1] × [−0.6, 0.6], A_K = ½I: only the x₂ rows (1 and 3 of the box)
    turn negative, at step 3 (1 − 0.6·1.75 = −0.05); row 0 stays at 1 − 0.175."""
    with pytest.raises(EmptySetError, match=r"after 3 step\(s\) row (1|3) of X_0"):
        max_rpi(0.5 * np.eye(2), box([-1, -1], [1, 1]), Box([-0.1, -0.6], [0.1, 0.6]))


def test_max_rpi_margin_just_above_the_room_is_kept() -> None:
    """A_K = 0, X_0 = [−1, 1]², W = [−w, w]² with w = 1 − 5·10⁻¹⁰: x⁺ = w ∈ X_0, so
    X_f = X_0 with margin 5·10⁻¹⁰ ≥ 10⁻¹⁰·max(1, |h|): kept as it is (not tightened, not
    empty although the step-1 right-hand sides are 5·10⁻¹⁰ < the LP feasibility tol)."""
    w = 1 - 5e-10
    res = max_rpi(np.zeros((2, 2)), box([-1, -1], [1, 1]), Box([-w, -w], [w, w]))
    assert res.tightened == 0.0
    np.testing.assert_allclose(res.certificate.margins, 5e-10, atol=1e-15)
    same_set(res.set, box([-1, -1], [1, 1]))


def test_max_rpi_margin_below_the_room_is_not_accepted() -> None:
    """The same with X_0 = [−10, 10]² and margin 5·10⁻¹⁰ < 10⁻¹⁰·10: the rerun tightens
    by δ = 2·10⁻⁷·10 per step, more than the margin, so no strictly certified set exists."""
    w = 10 - 5e-10
    with pytest.raises(EmptySetError):
        max_rpi(np.zeros((2, 2)), box([-10, -10], [10, 10]), Box([-w, -w], [w, w]))


def test_tightening_is_twice_the_containment_tolerance_times_the_scale() -> None:
    """δ = 2 τ max(1, max|h|): with max|h| = ½ the scale is 1; a custom tolerance is used."""
    from umpc_cli.core.tolerances import DEFAULT_TOLERANCES

    res = max_pi(NILPOTENT, box([-0.5, -0.5], [0.5, 0.5]))
    assert res.tightened == pytest.approx(2e-7)
    tol = replace(DEFAULT_TOLERANCES, containment=1e-6)
    res = max_pi(NILPOTENT, box([-0.5, -0.5], [0.5, 0.5]), tol=tol)
    assert res.tightened == pytest.approx(2e-6)
    same_set(res.set, box([-0.5, -0.5], [0.5, 0.5]), inner=2 * res.tightened + 1e-12)
    strictly_certified(res, NILPOTENT, None)


def test_max_rpi_3d_asymmetric_x0_matches_the_long_intersection() -> None:
    """X_0 = [−1, 0.4] × [−1, 0.6] × [−0.5, 1] with a slanted row: a wrong bounding box
    (e.g. lo = −up) would call rows implied that are not."""
    A_K = np.array([[0.6, 0.3, 0.0], [-0.2, 0.5, 0.1], [0.0, 0.4, -0.3]])
    W = Box(-0.05 * np.ones(3), 0.05 * np.ones(3))
    H = np.vstack([np.eye(3), -np.eye(3), [[1.0, 1.0, 1.0]]])
    h = np.array([0.4, 0.6, 1.0, 1.0, 1.0, 0.5, 1.2])
    res = max_rpi(A_K, HPolytope(H, h), W)
    exact = _long_intersection(A_K, H, h, W)
    D = _sphere_directions(300, seed=2)
    gap = exact.support(D) - res.set.support(D)
    assert gap.min() >= -1e-8 and gap.max() <= 10 * res.iterations * res.tightened + 1e-8
    strictly_certified(res, A_K, W)


# --- mRPI: budget, requested ε, Raković's conditions for an asymmetric W, excess ------------


def test_mrpi_outer_budget_and_requested_epsilon() -> None:
    res = mrpi_outer(A_K_EX31, W_EX31, 1e-4)
    assert res.requested == 1e-4
    again = mrpi_outer(A_K_EX31, W_EX31, 1e-4, max_s=res.s)  # a budget of exactly s suffices
    assert again.s == res.s
    with pytest.raises(NotConvergedError, match=f"no s ≤ {res.s - 1} reaches ε = 0.0001"):
        mrpi_outer(A_K_EX31, W_EX31, 1e-4, max_s=res.s - 1)


def test_mrpi_outer_rakovic_conditions_for_an_asymmetric_w() -> None:
    """M(s) = max_j h(F_s, ±e_j) over both signs: for a triangle W the two differ."""
    from umpc_cli.core.sets.basic import VPolytope

    W = VPolytope(-np.array(TRIANGLE))  # widest on the −e_j side
    A_K = np.array([[0.5, 0.2], [0.0, -0.4]])
    eps = 1e-5
    res = mrpi_outer(A_K, W, eps)
    E = np.vstack([np.eye(2), -np.eye(2)])

    def M_of(k: int) -> float:
        return float(reachable_set(A_K, W, k).support(E).max())

    # −W's facets by hand: y ≤ 0.1, x ≤ 0.1, −0.25x − 0.3y ≤ 0.02
    Fa, Fb = np.array([[0.0, 1.0], [1.0, 0.0], [-0.25, -0.3]]), np.array([0.1, 0.1, 0.02])

    def alpha_of(k: int) -> float:  # smallest α with A_Kᵏ v ∈ α W for every vertex v
        AV = -np.array(TRIANGLE) @ np.linalg.matrix_power(A_K, k).T
        return float(np.max(AV @ Fa.T / Fb))

    assert res.alpha == pytest.approx(alpha_of(res.s), rel=1e-12)
    sampled = _contraction_by_directions(np.linalg.matrix_power(A_K, res.s), W)
    assert sampled - 1e-15 <= res.alpha
    assert res.alpha <= eps / (eps + M_of(res.s))
    assert alpha_of(res.s - 1) > eps / (eps + M_of(res.s - 1))
    assert res.epsilon == pytest.approx(res.alpha / (1 - res.alpha) * M_of(res.s), rel=1e-12)


def test_mrpi_outer_off_centre_ellipsoid_is_not_supported() -> None:
    from umpc_cli.core.sets.basic import Ellipsoid

    W = Ellipsoid(np.eye(2), np.array([0.1, 0.0]), radius=1.0)
    with pytest.raises(AssumptionError, match="ellipsoid centred at 0") as exc:
        mrpi_outer(0.5 * np.eye(2), W, 1e-3)
    assert exc.value.check == "W supported by mRPI"


def test_excess_is_the_largest_support_gap() -> None:
    """P = the exact box [−2w, 2w]² pushed out by 0.1 on the −x₁ side: excess 0.1, found
    in the direction (−1, 0)."""
    w = 0.1
    res = mrpi_outer(0.5 * np.eye(2), Box([-w, -w], [w, w]), 1e-6)
    P = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.array([2 * w, 2 * w, 2 * w + 0.1,
                                                                  2 * w]))
    assert res.excess(P) == pytest.approx(0.1, abs=1e-9)
    assert res.excess(res.to_hpolytope()) == pytest.approx(0.0, abs=1e-12)


def test_mrpi_outer_explicit_polytope_of_an_asymmetric_w_in_3d() -> None:
    from umpc_cli.core.sets.basic import VPolytope

    W = VPolytope(np.array([[-0.1, -0.1, -0.1], [0.2, -0.1, -0.1], [-0.1, 0.15, -0.1],
                            [-0.1, -0.1, 0.25]]))
    A_K = np.diag([0.5, 0.2, -0.3])
    res = mrpi_outer(A_K, W, 1e-4)
    S = res.to_hpolytope()
    D = _sphere_directions(200, seed=3)
    np.testing.assert_allclose(S.support(D), res.set.support(D), rtol=1e-7, atol=1e-10)


def test_unique_directions_two_across_the_cut_merge_into_one() -> None:
    from umpc_cli.core.sets.invariant import _unique_directions

    a = np.pi - 1e-4
    U = _unique_directions(np.array([[np.cos(a), np.sin(a)], [np.cos(-a), np.sin(-a)]]))
    assert len(U) == 1


# --- the certificate from the iteration's multipliers -----------------------------------------

SLANTED = (np.array([[0.6, 0.3, 0.0], [-0.2, 0.5, 0.1], [0.0, 0.4, -0.3]]),
           HPolytope(np.vstack([np.eye(3), -np.eye(3), [[1.0, 1.0, 1.0]], [[1.0, -2.0, 0.5]]]),
                     np.array([1.0, 1, 1, 1, 1, 1, 1.2, 1.5])),
           Box(-0.05 * np.ones(3), 0.05 * np.ones(3)))


def _hinted_run():  # noqa: ANN202
    from umpc_cli.core.sets.invariant import _iterate
    from umpc_cli.core.tolerances import DEFAULT_TOLERANCES

    A_K, X0, W = SLANTED
    return _iterate(A_K, X0, W, 200, DEFAULT_TOLERANCES, "X_f", 2e-7)


def test_hinted_certificate_needs_few_lps_and_is_below_the_fresh_one() -> None:
    """max_rpi's certificate takes the multipliers its iteration found (a kept successor's
    own row, the LP duals that found a successor implied): most facets need no LP, and
    each margin is a weak-duality lower bound, never above the fresh LPs' margin."""
    A_K, _, W = SLANTED
    run = _hinted_run()
    hinted = certify_rpi(A_K, run.set, W, hints=run.hints)
    fresh = certify_rpi(A_K, run.set, W)
    assert hinted.fresh_lps < run.set.n_facets // 2
    assert fresh.fresh_lps == run.set.n_facets
    assert hinted.worst >= 0.0
    assert np.all(hinted.margins <= fresh.margins + 1e-12)
    np.testing.assert_allclose(hinted.worst, fresh.worst, atol=1e-12)


def test_hinted_certificate_of_a_shrunk_facet_fails() -> None:
    """With the same hints, each tight facet shrunk by 1 % is refused: the hints only
    propose multipliers, the bound is over the certified set's own rows."""
    A_K, _, W = SLANTED
    run = _hinted_run()
    cert = certify_rpi(A_K, run.set, W, hints=run.hints)
    tight = np.flatnonzero(cert.margins < 1e-6)
    assert tight.size > 0
    for i in tight:
        b = run.set.b.copy()
        b[i] *= 0.99
        shrunk = HPolytope(run.set.A, b)
        assert certify_rpi(A_K, shrunk, W, hints=run.hints).worst < -1e-4
        assert certify_rpi(A_K, shrunk, W).worst < -1e-4


def test_hinted_certificate_with_wrong_multipliers_is_still_a_lower_bound() -> None:
    """Hints of random multipliers (and the box of another set) change which bound is
    found, never its soundness: every margin stays ≤ the fresh one."""
    from umpc_cli.core.sets.invariant import Hints

    A_K, _, W = SLANTED
    run = _hinted_run()
    rng = np.random.default_rng(3)
    k = run.hints.rows.shape[0]
    duals = {r: (np.arange(k), rng.uniform(0.0, 2.0, k)) for r in range(k)}
    lo, up = run.hints.box
    wrong = Hints(run.hints.rows, (lo, up), duals)
    fresh = certify_rpi(A_K, run.set, W)
    cert = certify_rpi(A_K, run.set, W, hints=wrong)
    assert np.all(cert.margins <= fresh.margins + 1e-12)


# --- rows that are their own successors; symmetric iterations (issue 20: Ω_λ's speed) ------

# ξ = (z, θ): z⁺ = −½z + θ + w, θ⁺ = θ (the invariant set for tracking's shape)
A_FIXED = np.array([[-0.5, 1.0], [0.0, 1.0]])
W_FIXED = LinearImage(np.array([[1.0], [0.0]]), Box([-0.05], [0.05]))


def test_fixed_rows_are_not_iterated_and_have_margin_zero_exactly() -> None:
    """The θ rows ``(0, ±1) ξ ≤ 0.9`` are their own successors (``a A = a``, ``h(W, a) = 0``):
    with ``fixed`` they get no successors and their margin is 0 by that identity (no LP);
    the set is the maximal RPI set (the long intersection) up to the per-step δ. Without
    ``fixed`` the δ of each step tightens them for ever."""
    H = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    h = np.array([1.0, 1.0, 0.9, 0.9])
    fixed = np.array([False, False, True, True])
    res = max_rpi(A_FIXED, HPolytope(H, h), W_FIXED, fixed=fixed)
    cert = res.certificate
    own = cert.own_successor
    assert own.sum() == 2 and np.all(cert.margins[own] == 0.0)
    assert cert.worst_moving > 0.0 and res.tightened > 0.0
    exact = _long_intersection(A_FIXED, H, h, W_FIXED)
    same_set(res.set, exact, inner=10 * res.iterations * res.tightened + 1e-8)
    strictly_certified(res, A_FIXED, W_FIXED)
    with pytest.raises(NotConvergedError):
        max_rpi(A_FIXED, HPolytope(H, h), W_FIXED, max_iter=60)


def test_symmetric_3d_iteration_answers_mirrors_without_lps(lp_count: list[int]) -> None:
    """A symmetric X_0 (rows in exact ± pairs, as a symmetric box or polytope gives): a
    row's mirror takes its LP's answer, so the iteration needs at most half the LPs; the
    set is still the long intersection and strictly certified."""
    A_K = np.array([[0.6, 0.3, 0.0], [-0.2, 0.5, 0.1], [0.0, 0.4, -0.3]])
    W = Box(-0.05 * np.ones(3), 0.05 * np.ones(3))
    S = np.vstack([np.eye(3), [[1.0, 1.0, 1.0]], [[1.0, -2.0, 0.5]]])
    H, h = np.vstack([S, -S]), np.tile([1.0, 1, 1, 1.2, 1.5], 2)
    count = lp_count
    res = max_rpi(A_K, HPolytope(H, h), W)
    with_mirrors = count[0]
    exact = _long_intersection(A_K, H, h, W)
    D = _sphere_directions(300, seed=3)
    gap = exact.support(D) - res.set.support(D)
    assert res.iterations > 1
    assert gap.min() >= -1e-8 and gap.max() <= 10 * res.iterations * res.tightened + 1e-8
    strictly_certified(res, A_K, W)
    # the same rows in an order with no exact mirror pairs (x_3's rows scaled): more LPs
    count[0] = 0
    H2, h2 = H.copy(), h.copy()
    H2[5], h2[5] = 2 * H2[5], 2 * h2[5]  # −(x+y+z) ≤ 1.2 written as −2(x+y+z) ≤ 2.4
    res2 = max_rpi(A_K, HPolytope(H2, h2), W)
    assert res2.set.n_facets == res.set.n_facets
    assert with_mirrors < count[0]


def test_support_bounds_hold_whatever_lp_gives_the_multipliers() -> None:
    """support_bounds over a 3-D polytope: on the polytope's own LP (its rows scaled by 2,
    as an iteration's LP holds them) the bounds equal the support within 1e-9; on an LP of
    another polytope (wrong multipliers) they are still upper bounds (weak duality over Ω's
    own rows), or a fresh LP's where those duals do not map onto Ω's facets."""
    from umpc_cli.core.sets.invariant import support_bounds
    from umpc_cli.core.sets.lp import PolytopeLP

    S = np.vstack([np.eye(3), [[1.0, 1.0, 1.0]], [[1.0, -2.0, 0.5]]])
    Omega = HPolytope(np.vstack([S, -S]), np.array([1.0, 1, 1, 1.2, 1.5, 0.8, 1, 0.9, 1.1, 1]))
    box = (-np.ones(3) - 1e-9, np.ones(3) + 1e-9)
    Y = _sphere_directions(40, seed=4)
    exact = Omega.support(Y)
    own = support_bounds(Omega, Y, box=box, lp=PolytopeLP(2 * Omega.A, 2 * Omega.b))
    assert np.all(own >= exact - 1e-12) and np.all(own <= exact + 1e-9)
    other = PolytopeLP(np.vstack([S, -S]), np.ones(10))  # another polytope's multipliers
    wrong = support_bounds(Omega, Y, box=box, lp=other)
    assert np.all(wrong >= exact - 1e-12)
    # an LP with a row Ω does not have (its duals cannot be mapped): a fresh LP, as tight
    cut = PolytopeLP(np.vstack([Omega.A, [[1.0, 1.0, 0.0]]]), np.append(Omega.b, 0.1))
    tight = support_bounds(Omega, Y, box=box, lp=cut)
    assert np.all(tight >= exact - 1e-12) and np.all(tight <= exact + 1e-9)
    # the facet directions need no LP at all, with or without one
    facets = support_bounds(Omega, Omega.A, box=box)
    np.testing.assert_allclose(facets, Omega.b, atol=1e-12)
