"""Probabilistic positively invariant (PPI) sets of chapter 4, by support functions and one LP.

The error ``s⁺ = A_K s + w`` (4.9) with only ``μ_ω = E[w]`` and ``Σ_ω = Cov[w]`` known:

* the Chebyshev confidence ellipsoid ``E(Σ_ω, μ_ω, n/ε)`` (4.12), support (4.22);
* a polytope ``R^ε(q) = {s : p_iᵀs ≤ q_i}`` on fixed normals that is RPI for
  ``w ∈ E(Σ_ω, μ_ω, n/ε)``, hence PPI with probability ``1 − ε`` (Proposition 4.3), from
  Trodden's one-step LP (4.23) with the corrections of ``papers.md`` §4.1 (the objective
  sums from i = 1, and the coupling row is ``p_jᵀξ_i ≤ c_j + d_j*``);
* the tightened nominal sets ``Z = X ⊖ R^{ε_x}``, ``V = U ⊖ K R^{ε_u}`` (4.26), the terminal
  set ``Z_f`` (Assumption 4.5) and the decrease condition (4.28).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from umpc_cli.core.linalg import min_eig_sym, spectral_radius
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Ellipsoid
from umpc_cli.core.sets.invariant import InvariantSetResult, max_pi
from umpc_cli.core.sets.lp import PolytopeLP, solve_lp
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import CERTIFICATE_ROOM, DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import AssumptionError, BadInputError, SolverError

#: Relative tolerance of the decrease condition (4.28), times ``‖P‖₂``: matrices printed to
#: 4–5 significant digits satisfy the Riccati inequality only up to about 10⁻⁶ ‖P‖
#: (thesis §4.5: min eigenvalue −6·10⁻⁵ with ‖P‖ ≈ 40, papers.md §9).
DECREASE_RTOL = 1e-5


def chebyshev_ellipsoid(mean: np.ndarray, cov: np.ndarray, eps: float) -> Ellipsoid:
    """``E(Σ_ω, μ_ω, n/ε)`` of (4.12): ``Pr(w ∈ E) ≥ 1 − ε`` for any law with these moments.

    Its support is ``h(E, y) = μ_ωᵀy + √(n yᵀΣ_ω y / ε)`` (4.22).
    """
    mean = np.asarray(mean, dtype=float).ravel()
    if not 0.0 < eps < 1.0:
        raise BadInputError(f"risk ε must be in (0, 1), got {eps}")
    return Ellipsoid(np.asarray(cov, dtype=float), mean, radius=float(np.sqrt(mean.size / eps)))


def origin_margin(E: Ellipsoid) -> float:
    """``1 − μᵀ(r²Σ)⁻¹μ``: positive iff ``0 ∈ int E`` (Assumption 4.3)."""
    c = E.center
    return float(1.0 - c @ np.linalg.solve(E.shape, c) / E.radius**2)


def template_normals(n: int, r: int | np.ndarray, rng: np.random.Generator | None = None
                     ) -> np.ndarray:
    """The fixed normals ``p_i`` of (4.20), unit rows.

    For ``n = 2`` and an integer ``r``: ``p_i = [sin(2π(i−1)/r), cos(2π(i−1)/r)]`` (thesis
    §4.5). For ``n > 2``: ``±e_i`` followed by ``r − 2n`` random unit directions drawn from
    ``rng`` (required then), so the template always bounds the set. An array ``r`` is taken
    as the user's own normals (rows, normalized here).
    """
    if not np.isscalar(r):
        P = np.atleast_2d(np.asarray(r, dtype=float))
        if P.shape[1] != n:
            raise BadInputError(f"normals must have {n} columns, got shape {P.shape}")
        norms = np.linalg.norm(P, axis=1, keepdims=True)
        if np.any(norms <= 0):
            raise BadInputError("normals must be nonzero")
        return P / norms
    r = int(r)
    if n == 2:
        t = 2 * np.pi * np.arange(r) / r
        return np.column_stack([np.sin(t), np.cos(t)])
    base = np.vstack([np.eye(n), -np.eye(n)])
    extra = max(r - 2 * n, 0)
    if extra == 0:
        return base
    if rng is None:
        raise BadInputError("random template normals for n > 2 need a generator")
    G = rng.standard_normal((extra, n))
    return np.vstack([base, G / np.linalg.norm(G, axis=1, keepdims=True)])


@dataclass(frozen=True, eq=False)
class TroddenResult:
    """``R^ε(q*) = {s : p_iᵀs ≤ q_i*}`` (4.21) with ``q* = c* + d*`` and the LP's effort."""

    R: HPolytope
    q: np.ndarray
    c: np.ndarray
    d: np.ndarray
    lp_iterations: int


def trodden_lp(
    A_K: np.ndarray, normals: np.ndarray, d: np.ndarray, *,
    tol: Tolerances = DEFAULT_TOLERANCES, name: str = "R", rows: str = "auto",
) -> TroddenResult:
    """Minimal template RPI set by Trodden's LP (4.23), corrected (papers.md §4.1)::

        max_{c, ξ} Σ_{i=1}^r c_i   s.t.  c_i ≤ p_iᵀA_K ξ_i,   p_jᵀξ_i ≤ c_j + d_j*  (all i, j)

    with ``d_i* = h(W, p_i)`` precomputed (4.22): one sparse LP in ``r(n+1)`` variables.

    ``rows="auto"`` solves the same LP by row generation: each ``ξ_i`` starts with the
    coupling rows of the normals best aligned with ``A_Kᵀp_i`` (the ones active at its
    vertex) plus a few bounding ones; rows violated by the answer are added and the LP
    re-solved until none is, so the answer is feasible, hence optimal, for the full LP
    (a relaxation's optimum that is feasible is optimal). An unbounded relaxation falls
    back to the full LP (``rows="all"``), which alone decides unboundedness.

    Raises
    ------
    AssumptionError
        ``check="Trodden LP bounded"`` if the LP is unbounded: no RPI set on these normals
        exists (always the case when ``A_K`` is not stable; ``ρ(A_K)`` is in the message).
    SolverError
        Any other non-optimal outcome.
    """
    P = np.asarray(normals, dtype=float)
    d = np.asarray(d, dtype=float).ravel()
    r, n = P.shape
    if rows == "auto" and r > 4 * n:
        mask = _initial_rows(A_K, P)
        for _ in range(r):
            res = _solve_restricted(A_K, P, d, mask, tol)
            if not res.ok:
                break
            xi = res.x[r:].reshape(r, n)
            slack = xi @ P.T - (res.x[:r] + d)[None, :]  # [i, j]: p_jᵀξ_i − c_j − d_j
            new = (slack > tol.feasibility * max(1.0, float(np.abs(d).max()))) & ~mask
            if not new.any():
                return _result(P, d, res, r, n)
            mask |= new
    res = _solve_restricted(A_K, P, d, np.ones((r, r), dtype=bool), tol)
    if res.status in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
        # c = 0, ξ = 0 is feasible whenever d ≥ 0, so "infeasible or unbounded" is unbounded
        rho = spectral_radius(A_K)
        why = ("A_K not stable" if rho >= 1.0 else
               "no RPI polytope on these normals (leave controller.normals unset: "
               "the default normals are chosen adaptively)")
        raise AssumptionError(
            f"Trodden LP unbounded: {why} (ρ(A_K) = {rho:.4g}) while computing {name}",
            check="Trodden LP bounded", rho=rho,
        )
    if not res.ok:
        raise SolverError(f"Trodden LP for {name} returned {res.status.value} (HiGHS)",
                          status=res.status.value)
    return _result(P, d, res, r, n)


def _initial_rows(A_K: np.ndarray, P: np.ndarray, k: int = 4) -> np.ndarray:
    """Pairs (i, j) to start from: the k normals p_j best aligned with A_Kᵀp_i, and for
    every i the normals best aligned with ±e_l (they bound ξ_i)."""
    r, n = P.shape
    D = P @ A_K
    D = D / np.maximum(np.linalg.norm(D, axis=1, keepdims=True), 1e-300)
    mask = np.zeros((r, r), dtype=bool)
    near = np.argsort(-(D @ P.T), axis=1)[:, :k]
    mask[np.arange(r)[:, None], near] = True
    E = np.vstack([np.eye(n), -np.eye(n)])
    mask[:, np.unique(np.argmax(E @ P.T, axis=1))] = True
    return mask


def _solve_restricted(A_K: np.ndarray, P: np.ndarray, d: np.ndarray, mask: np.ndarray,
                      tol: Tolerances):  # noqa: ANN202 - LPResult
    """(4.23) with only the coupling rows ``p_jᵀξ_i ≤ c_j + d_j`` for ``mask[i, j]``."""
    r, n = P.shape
    PA = P @ A_K  # row i: p_iᵀ A_K
    rows1 = sp.hstack([sp.eye(r), -sp.block_diag([PA[i:i + 1] for i in range(r)])])
    I, J = np.nonzero(mask)
    k = I.size
    row = np.repeat(np.arange(k), n + 1)
    col = np.column_stack([J, r + I[:, None] * n + np.arange(n)[None, :]]).ravel()
    val = np.column_stack([-np.ones(k), P[J]]).ravel()
    rows2 = sp.csr_matrix((val, (row, col)), shape=(k, r * (n + 1)))
    A_ub = sp.vstack([rows1, rows2], format="csc")
    b_ub = np.concatenate([np.zeros(r), d[J]])
    cost = np.concatenate([np.ones(r), np.zeros(r * n)])
    return solve_lp(cost, A_ub, b_ub, maximize=True, tol=tol)


def _result(P: np.ndarray, d: np.ndarray, res, r: int, n: int) -> TroddenResult:  # noqa: ANN001
    c = res.x[:r]
    q = c + d
    return TroddenResult(HPolytope(P, q), q, c, d, res.iterations)


def ppi_margins(A_K: np.ndarray, R: HPolytope, E: ConvexSet) -> np.ndarray:
    """``q_j − h(R, A_Kᵀp_j) − h(E, p_j)`` per normal: all ≥ 0 iff (4.17)
    ``A_K R ⊕ E ⊆ R`` holds (Proposition 4.3). Fresh LPs over R, independent of (4.23)."""
    lp = PolytopeLP(R.A, R.b)
    reach = lp.support_upper(R.A @ A_K, what="PPI check (4.17)")  # certified upper bounds
    return R.b - reach - E.support(R.A)


def tighten(P: HPolytope, S: ConvexSet, M: np.ndarray | None = None) -> HPolytope:
    """``P ⊖ M S = {y : a_iᵀy ≤ b_i − h(S, Mᵀa_i)}`` (4.26, by support functions)."""
    Y = P.A if M is None else P.A @ M
    return HPolytope(P.A, P.b - S.support(Y))


def tightened_sets(
    X: HPolytope, U: HPolytope, K: np.ndarray, R_x: HPolytope, R_u: HPolytope
) -> tuple[HPolytope, HPolytope]:
    """``Z = X ⊖ R^{ε_x}(q*)`` and ``V = U ⊖ K R^{ε_u}(q*)`` (4.26)."""
    return tighten(X, R_x), tighten(U, R_u, K)


def terminal_set(
    A_Kf: np.ndarray, K_f: np.ndarray, Z: HPolytope, V: HPolytope, *,
    tol: Tolerances = DEFAULT_TOLERANCES, max_iter: int = 200,
    max_facets: int | None = None,
) -> InvariantSetResult:
    """``Z_f``: maximal PI set of ``z⁺ = A_{K_f} z`` in ``Z ∩ {z : K_f z ∈ V}`` (4.27),
    shrunk by the certificate room (:func:`terminal_constraints` with ``room=True``); a set
    over ``max_facets`` is returned uncertified (:func:`~umpc_cli.core.sets.invariant.
    max_rpi`), for the caller to replace."""
    return max_pi(A_Kf, terminal_constraints(K_f, Z, V, room=True), tol=tol,
                  max_iter=max_iter, name="Z_f", max_facets=max_facets)


def terminal_constraints(K_f: np.ndarray, Z: HPolytope, V: HPolytope, *,
                         room: bool = False) -> HPolytope:
    """``Z ∩ {z : K_f z ∈ V}``, the set Z_f must lie in (4.27); with ``room``, every
    right-hand side lowered by ``CERTIFICATE_ROOM·max(1, |b_i|)``, so that a Z_f built in
    it is seen inside the exact set by fresh LPs with a margin ≥ 0 (never ±1e-16)."""
    b = np.concatenate([Z.b, V.b])
    if room:
        b = b - CERTIFICATE_ROOM * np.maximum(1.0, np.abs(b))
    return HPolytope(np.vstack([Z.A, V.A @ K_f]), b)


@dataclass(frozen=True, eq=False)
class TerminalSet:
    """``Z_f`` and how it was found: the maximal PI set (4.27) when it is finitely
    determined within the facet budget, else a scaled PI template inside it."""

    set: HPolytope
    iterations: int
    exact_maximal: bool
    how: str


def bounded_terminal_set(
    A_Kf: np.ndarray, K_f: np.ndarray, Z: HPolytope, V: HPolytope, R: HPolytope | None,
    A_K: np.ndarray, *, max_facets: int, tol: Tolerances = DEFAULT_TOLERANCES,
    max_iter: int = 200,
) -> TerminalSet:
    """``Z_f`` with at most ``max_facets`` facets (Assumption 4.5-1).

    The maximal PI set (:func:`terminal_set`) when it fits; otherwise, where ``K_f = K``,
    ``θR`` with ``R`` the PPI polytope (RPI for ``A_K`` and a set containing 0, hence PI:
    ``A_K R ⊆ A_K R ⊕ E ⊆ R``) and ``θ = min_i b_i / h(R, y_i)`` over the rows ``y_iᵀz ≤
    b_i`` of ``Z ∩ {z : K_f z ∈ V}``: PI, inside the constraints, so inside the maximal PI
    set, with R's facet count. ``R = None`` (output feedback: the PPI set lives in the
    space of ξ = [e; x̂ − z], not of z): no fallback.
    """
    from umpc_cli.errors import NotConvergedError

    Y = terminal_constraints(K_f, Z, V, room=True)
    try:
        res = terminal_set(A_Kf, K_f, Z, V, tol=tol, max_iter=max_iter,
                           max_facets=max_facets)
    except NotConvergedError:
        res = None
    if res is not None and res.set.n_facets <= max_facets:
        return TerminalSet(res.set, res.iterations, True,
                           f"maximal PI set, {res.iterations} iterations, "
                           f"{res.set.n_facets} inequalities")
    why = ("the maximal PI set was not finitely determined within the iteration budget"
           if res is None else f"the maximal PI set has {res.set.n_facets} > max_facets "
           f"= {max_facets} facets")
    if R is None or not np.array_equal(A_Kf, A_K) or R.n_facets > max_facets:
        if res is None:
            raise NotConvergedError(f"Z_f: {why}; raise controller.options.max_iterations")
        raise AssumptionError(f"Z_f: {why}, and no template fallback applies (it needs "
                              "K_f = K and the state measured): raise "
                              "controller.options.max_facets",
                              check="Z_f within max_facets",
                              field="controller.options.max_facets")
    h = R.support(Y.A)
    theta = float(np.min(Y.b / np.maximum(h, 1e-300)))
    Z_f = HPolytope(R.A, theta * R.b)  # Y has the room: h(Z_f, y_i) ≤ b_i − room
    return TerminalSet(Z_f, 0 if res is None else res.iterations, False,
                       f"θ·(PPI polytope R_x), θ = {theta:.4g}, {Z_f.n_facets} inequalities: "
                       + why)


def decrease_margin(
    A_Kf: np.ndarray, K_f: np.ndarray, P: np.ndarray, Q: np.ndarray, R: np.ndarray
) -> float:
    """Smallest eigenvalue of ``P − A_{K_f}ᵀPA_{K_f} − Q − K_fᵀRK_f``: (4.28) holds on any
    set containing 0 in its interior iff it is ≥ 0 (compare with ``−DECREASE_RTOL ‖P‖₂``)."""
    M = P - A_Kf.T @ P @ A_Kf - Q - K_f.T @ R @ K_f
    return min_eig_sym(M)
