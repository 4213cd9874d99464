"""Bounded-complexity template sets: outer RPI sets by Trodden's LP on chosen normals.

Where a polytope enters an online problem (S of the rigid tube and Mayne–Langson, the PPI
sets of ch. 4) its facet count is the QP's row count, so it is built on a *template*:
``R(q) = {x : p_iᵀx ≤ q_i}`` with at most ``max_facets`` unit normals ``p_i``, and ``q``
the least solution of ``A_K R(q) ⊕ W ⊆ R(q)`` — Trodden's one-step LP (4.23), solved by
:func:`umpc_cli.core.synthesis.ppi.trodden_lp`. Every such set

* contains the minimal RPI set (it is RPI, and every RPI set contains X_O), so tightenings
  by it are never smaller than the exact ones;
* is certified RPI by a fresh LP per facet (:func:`certify_rpi`), after a scaling that
  makes the margin nonnegative if rounding left it slightly negative.

Normals (:func:`base_normals`): ``±e_i``, ``±e_i ± e_j`` (while within budget), the
constraint rows and W's facet normals; while the LP is unbounded, the orbit ``p A_Kᵏ``
of the current normals is added ("directions from A_K"). Then the template is refined
adaptively: among candidate directions (``A_Kᵀ``-images of the normals and the pair
directions), those where ``R`` exceeds the ε-outer minimal RPI set ``F`` the most are
added, until the relative excess is below ``rtol`` or the budget is spent.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.invariant import certify_rpi
from umpc_cli.core.sets.lp import PolytopeLP
from umpc_cli.core.sets.polytope import HPolytope, remove_redundancy
from umpc_cli.core.synthesis.ppi import TroddenResult, trodden_lp
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import AssumptionError

#: Default facet budget of template sets (``controller.options.max_facets``).
DEFAULT_MAX_FACETS = 100
#: Refinement stops when ``max_d (h(R, d) − h(F, d)) / h(F, d)`` over the candidates is below this.
DEFAULT_RTOL = 0.05

Progress = Callable[[str], None]


def unit_rows(P: np.ndarray) -> np.ndarray:
    """Rows scaled to unit 2-norm (zero rows dropped)."""
    P = np.atleast_2d(np.asarray(P, dtype=float))
    nrm = np.linalg.norm(P, axis=1)
    keep = nrm > 1e-12 * max(1.0, float(nrm.max(initial=0.0)))
    return P[keep] / nrm[keep, None]


def add_new(P: np.ndarray, C: np.ndarray, cos_tol: float = 1e-6) -> np.ndarray:
    """``P`` followed by the rows of ``C`` not (nearly) parallel to a row already kept."""
    P, C = unit_rows(P), unit_rows(C)
    out = np.empty((P.shape[0] + C.shape[0], P.shape[1] if P.size else C.shape[1]))
    k = P.shape[0]
    out[:k] = P
    for c in C:
        if not k or float(np.max(out[:k] @ c)) < 1.0 - cos_tol:
            out[k] = c
            k += 1
    return out[:k]


def pair_directions(n: int) -> np.ndarray:
    """``±e_i ± e_j`` (i < j), normalized: ``2n(n − 1)`` directions."""
    rows = []
    for i in range(n):
        for j in range(i + 1, n):
            for si in (1.0, -1.0):
                for sj in (1.0, -1.0):
                    v = np.zeros(n)
                    v[i], v[j] = si, sj
                    rows.append(v / np.sqrt(2.0))
    return np.asarray(rows).reshape(-1, n)


def shape_matrix(A_K: np.ndarray, W: ConvexSet) -> np.ndarray:
    """``L`` with ``LLᵀ = Σ``, ``Σ = A_K Σ A_Kᵀ + diag(w̄²)`` (w̄ the half-widths of W):
    the ellipsoid ``L·B₂`` has the shape of the minimal RPI set to second order."""
    from scipy.linalg import solve_discrete_lyapunov

    n = A_K.shape[0]
    h = W.support(np.vstack([np.eye(n), -np.eye(n)]))
    half = np.maximum((h[:n] + h[n:]) / 2, 1e-12 * max(1.0, float(h.max())))
    Sig = solve_discrete_lyapunov(A_K, np.diag(half**2))
    Sig = (Sig + Sig.T) / 2 + 1e-14 * np.trace(Sig) * np.eye(n)
    return np.linalg.cholesky(Sig)


def base_normals(n: int, rows: np.ndarray, W: ConvexSet, max_facets: int,
                 A_K: np.ndarray | None = None) -> np.ndarray:
    """``±e_i``, the constraint rows ``±η_i``, W's facet normals; with ``A_K`` also the
    normals ``L⁻ᵀu`` of the minimal RPI set's shape (:func:`shape_matrix`) for
    ``u = ±e_i, ±e_i ± e_j``; then ``±e_i ± e_j``, while the budget allows."""
    E = np.vstack([np.eye(n), -np.eye(n)])
    P = add_new(E, np.vstack([rows, -rows]) if rows.size else np.zeros((0, n)))
    if W.is_polytopic:
        try:
            P = add_new(P, W.to_hpolytope().A)
        except Exception:  # noqa: BLE001 - W's facets are only a hint
            pass
    pairs = pair_directions(n)
    if A_K is not None:
        L = shape_matrix(A_K, W)
        P = add_new(P, np.linalg.solve(L.T, np.vstack([E, pairs]).T).T)
    P = add_new(P, pairs)
    return P[:max_facets]


@dataclass(frozen=True, eq=False)
class TemplateRPI:
    """A certified template RPI set and how it was found."""

    set: HPolytope
    margin: float  # worst facet margin of the independent certificate (≥ 0)
    excess: float  # max relative excess over F on the candidate directions last measured
    rounds: int
    normals_tried: int


def template_rpi(
    A_K: np.ndarray, W: ConvexSet, F: ConvexSet, rows: np.ndarray, *,
    max_facets: int = DEFAULT_MAX_FACETS, rtol: float = DEFAULT_RTOL, max_rounds: int = 1,
    tol: Tolerances = DEFAULT_TOLERANCES, name: str = "S", progress: Progress | None = None,
) -> TemplateRPI:
    """Outer RPI set of ``x⁺ = A_K x + w`` on at most ``max_facets`` normals (see module).

    ``F`` is any outer approximation of the minimal RPI set with a cheap support function
    (the ε-outer set ``F(α, s)``, kept implicit); it only steers the refinement.

    The least solution of Trodden's fixed point ``q = T(q)``, ``T(q)_i = h(R(q), A_Kᵀp_i) +
    h(W, p_i)`` (what the LP (4.23) computes) is found by min-policy iteration
    (:func:`policy_iteration`) from the RPI start ``cΩ`` (:func:`contractive_normals`):
    every iterate is itself RPI, so stopping early is safe. Falls back to the LP (4.23)
    when Ω has more than ``max_facets`` facets.

    Raises
    ------
    AssumptionError
        ``check=f"{name} template within max_facets"`` if no RPI set is found on
        ``max_facets`` normals.
    """
    n = A_K.shape[0]
    if max_facets < 2 * n:
        raise AssumptionError(f"{name}: max_facets = {max_facets} < 2n = {2 * n}: a bounded "
                              "template needs at least ±e_i", check=f"{name} template within "
                              "max_facets", field="controller.options.max_facets")
    P = base_normals(n, rows, W, max_facets, A_K)
    try:
        omega, c = contractive_start(A_K, W, F, rows, P, max_facets, name)
    except AssumptionError as too_large:
        start = modal_start(A_K, W, max_facets)
        if start is None:
            if progress is not None:
                progress(f"{name}: λ-contractive start too large; Trodden LP on {len(P)} "
                         "normals")
            try:
                res = trodden_lp(A_K, P, W.support(P), tol=tol, name=name)
            except AssumptionError:
                raise _over_budget(too_large, A_K, max_facets) from None
            omega = None
            P, q = res.R.A, res.q
        else:
            omega, c = start
            if progress is not None:
                progress(f"{name}: modal λ-contractive start, {omega.n_facets} facets")
    if omega is not None:
        P = add_new(omega.A, P)[:max_facets]
        q = c * PolytopeLP(omega.A, omega.b, tol=tol).support(P, what=f"{name} start")
        q = policy_iteration(A_K, P, q, W.support(P), tol=tol, progress=progress, name=name)
    R = HPolytope(P, q)
    excess, rounds = np.inf, 0
    pairs = pair_directions(n)
    for rounds in range(1, max_rounds + 1):
        cand = add_new(np.zeros((0, n)), np.vstack([R.A @ A_K, -(R.A @ A_K), pairs]))
        cand = cand[np.max(cand @ R.A.T, axis=1) < 1.0 - 1e-6]
        if not cand.size:
            excess = 0.0
            break
        hF = F.support(cand)
        hR = R.support(cand)
        rel = (hR - hF) / np.maximum(np.abs(hF), 1e-12)
        excess = float(rel.max())
        room = max_facets - R.n_facets
        if excess <= rtol or room <= 0:
            break
        pick = np.argsort(-rel)[:room]
        pick = pick[rel[pick] > rtol]
        # the set is unchanged by rows at its own support values: still RPI, then tightened
        P = np.vstack([R.A, cand[pick]])
        q = policy_iteration(A_K, P, np.concatenate([R.b, hR[pick]]), W.support(P), tol=tol,
                             progress=progress, name=name)
        R = HPolytope(P, q)
        if progress is not None:
            progress(f"{name}: refinement round {rounds}, {R.n_facets} normals, "
                     f"excess {excess:.3g}")
    R = remove_redundancy(R, tol)
    R, margin = certified(A_K, R, W, tol)
    return TemplateRPI(R, margin, excess, rounds, int(P.shape[0]))


def policy_iteration(A_K: np.ndarray, P: np.ndarray, q: np.ndarray, d: np.ndarray, *,
                     tol: Tolerances = DEFAULT_TOLERANCES, max_iter: int = 50,
                     rtol: float = 1e-6, progress: Progress | None = None, name: str = "S",
                     ) -> np.ndarray:
    """Min-policy iteration for ``q = T(q)``, ``T(q)_i = h(R(q), A_Kᵀp_i) + d_i``, from an
    RPI start (``T(q) ≤ q``).

    By LP duality ``h(R(q), y) = min {λᵀq : λ ≥ 0, Pᵀλ = y}``, so T is a minimum of affine
    maps. With the optimal multipliers ``Λ`` at q (rows ``λ_i``), the policy's fixed point
    ``q⁺ = (I − Λ)⁻¹ d`` satisfies ``T(q⁺) ≤ Λq⁺ + d = q⁺``: every iterate is RPI, and
    ``q⁺ ≤ q`` (``ρ(Λ) < 1`` because ``Λq < q`` with ``q > 0``). Stops when a step gains less
    than ``rtol`` (relative) or the new point fails to improve; returns the last RPI point.
    """
    PA = P @ A_K
    r = P.shape[0]
    lp = PolytopeLP(P, q, tol=tol)
    for k in range(max_iter):
        if progress is not None:
            progress(f"{name}: policy iteration {k + 1}, {r} normals, Σq = {q.sum():.6g}")
        Lam = np.zeros((r, r))
        for i in range(r):
            res = lp.maximize(PA[i])
            if not res.ok:
                return q
            Lam[i] = _multipliers(P, q, res, PA[i])
        try:
            new = np.linalg.solve(np.eye(r) - Lam, d)
        except np.linalg.LinAlgError:
            return q
        if not np.all(np.isfinite(new)) or np.any(new <= 0):
            return q
        new = np.minimum(new, q)
        if np.max((q - new) / np.maximum(np.abs(q), 1e-300)) <= rtol:
            return new
        q = new
        for i in range(r):  # same rows, new right-hand sides: HiGHS keeps its basis
            lp.set_upper(i, float(q[i]))
    return q


def _multipliers(P: np.ndarray, q: np.ndarray, res, y: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """Nonnegative ``λ`` with ``Pᵀλ = y`` supported on the rows active at ``res.x``."""
    if res.row_dual is not None and res.row_dual.size == P.shape[0]:
        return np.maximum(res.row_dual, 0.0)
    from scipy.optimize import nnls

    act = np.flatnonzero(P @ res.x >= q - 1e-9 * (1.0 + np.abs(q)))
    lam = np.zeros(P.shape[0])
    lam[act] = nnls(P[act].T, y)[0]
    return lam


#: The λ-contractive set of A_K/λ is given up once its iteration keeps this many rows per
#: facet of the budget (the shipped examples end with ≤ 2.4 rows kept per facet).
ROWS_PER_FACET = 3

#: Modal coordinates are used only while ``cond(T)`` stays below this (else rounding in
#: ``T⁻¹`` would blur the contraction).
MAX_MODAL_COND = 1e8


def modal_blocks(A_K: np.ndarray) -> tuple[np.ndarray, list[tuple[slice, float]]] | None:
    """Real modal coordinates of ``A_K``: ``T`` with ``T⁻¹A_K T`` block diagonal, a 1×1
    block ``λ`` per real eigenvalue and the 2×2 block ``r·Rot(−θ)`` (``[vr, vi]`` of the
    eigenvector of ``re^{iθ}``, θ > 0) per complex pair; returns ``(T⁻¹, [(rows, r)])``, or
    ``None`` when A_K is not (well) diagonalizable (``cond(T) > MAX_MODAL_COND``)."""
    ev, V = np.linalg.eig(A_K)
    n = A_K.shape[0]
    scale = max(1.0, float(np.abs(ev).max(initial=0.0)))
    cols: list[np.ndarray] = []
    blocks: list[tuple[slice, float]] = []
    for i in np.argsort(-np.abs(ev), kind="stable"):
        lam, v = ev[i], V[:, i]
        if abs(lam.imag) <= 1e-12 * scale:
            blocks.append((slice(len(cols), len(cols) + 1), abs(lam.real)))
            cols.append(np.real(v) / max(np.linalg.norm(np.real(v)), 1e-300))
        elif lam.imag > 0:
            blocks.append((slice(len(cols), len(cols) + 2), abs(lam)))
            cols += [np.real(v), np.imag(v)]
    if len(cols) != n:
        return None
    T = np.column_stack(cols)
    if not np.all(np.isfinite(T)) or np.linalg.cond(T) > MAX_MODAL_COND:
        return None
    return np.linalg.inv(T), blocks


def modal_contractive(A_K: np.ndarray, budget: int, target: float | None = None
                      ) -> tuple[HPolytope, float] | None:
    """A λ-contractive polytope ``Ω`` (``A_K Ω ⊆ λΩ``) on at most ``budget`` facets from the
    modes of A_K: in real modal coordinates z = T⁻¹x the product of an interval per real
    eigenvalue and a regular m_j-gon per complex pair ``r_j e^{±iθ_j}``. The block is
    ``r_j`` times a rotation and the m-gon's inscribed circle has radius ``cos(π/m)`` of
    its circumscribed one, so the rotated, scaled m-gon lies in ``r_j/cos(π/m)`` times
    itself: ``λ = max_j r_j / cos(π/m_j)`` (``|λ_j|`` for an interval). Sides are added
    where λ is largest until ``λ ≤ target`` (default ``(1 + ρ)/2``) or the budget is spent.
    Returns ``(Ω, λ)``, or ``None`` without modal coordinates or with ``λ ≥ 1`` on the
    budget (:func:`modal_budget` says how many facets would do)."""
    modal = modal_blocks(A_K)
    if modal is None:
        return None
    Tinv, blocks = modal
    rho = max(r for _, r in blocks)
    if rho >= 1.0:
        return None
    target = (1.0 + rho) / 2.0 if target is None else target
    sides = [2 if sl.stop - sl.start == 1 else 4 for sl, _ in blocks]

    def lam_of(j: int) -> float:
        r = blocks[j][1]
        return r if sides[j] == 2 and blocks[j][0].stop - blocks[j][0].start == 1 \
            else r / np.cos(np.pi / sides[j])

    while sum(sides) < budget:
        lams = [lam_of(j) for j in range(len(blocks))]
        j = int(np.argmax(lams))
        if lams[j] <= target or blocks[j][0].stop - blocks[j][0].start == 1:
            break
        sides[j] += 1
    lam = max(lam_of(j) for j in range(len(blocks)))
    if sum(sides) > budget or lam >= 1.0:
        return None
    rows = []
    for (sl, _), m in zip(blocks, sides, strict=True):
        block = Tinv[sl]
        if block.shape[0] == 1:
            rows += [block[0], -block[0]]
        else:
            phi = 2.0 * np.pi * np.arange(m) / m
            rows += list(np.column_stack([np.cos(phi), np.sin(phi)]) @ block)
    A = np.asarray(rows)
    nrm = np.linalg.norm(A, axis=1)
    return HPolytope(A / nrm[:, None], 1.0 / nrm), float(lam)


def modal_budget(A_K: np.ndarray) -> int | None:
    """The fewest facets of a contractive modal polytope (:func:`modal_contractive`) with
    λ ≤ (1 + ρ)/2, or ``None`` without modal coordinates: the budget to name."""
    modal = modal_blocks(A_K)
    if modal is None:
        return None
    _, blocks = modal
    rho = max(r for _, r in blocks)
    if rho >= 1.0:
        return None
    lam = (1.0 + rho) / 2.0
    total = 0
    for sl, r in blocks:
        if sl.stop - sl.start == 1:
            total += 2
        else:
            m = 4
            while r / np.cos(np.pi / m) > lam:
                m += 1
            total += m
    return total


def modal_start(A_K: np.ndarray, W: ConvexSet, max_facets: int
                ) -> tuple[HPolytope, float] | None:
    """A modal λ-contractive Ω on at most half the budget (the rest for the base normals)
    and ``c`` with ``cΩ`` RPI, as :func:`contractive_start`; ``None`` if there is none."""
    got = modal_contractive(A_K, max(max_facets // 2, 2 * A_K.shape[0]))
    if got is None:
        return None
    omega, lam = got
    c = float(np.max(W.support(omega.A) / ((1.0 - lam) * omega.b)))
    return omega, c * (1.0 + 1e-9)


def _over_budget(exc: AssumptionError, A_K: np.ndarray, max_facets: int) -> AssumptionError:
    """The refusal, naming the facet budget a modal start would fit in."""
    need = modal_budget(A_K)
    if need is None or need <= max_facets // 2:
        return exc
    ctx = {k: v for k, v in exc.context.items() if k != "check"}
    return AssumptionError(f"{exc.message}; a modal λ-contractive start needs "
                           f"max_facets ≥ {2 * need}", check=exc.check, **ctx)


def contractive_start(A_K: np.ndarray, W: ConvexSet, F: ConvexSet, rows: np.ndarray,
                      P: np.ndarray, max_facets: int, name: str
                      ) -> tuple[HPolytope, float]:
    """A λ-contractive polytope Ω (:func:`contractive_normals`) and ``c`` with ``cΩ`` RPI:
    ``A_K cΩ ⊕ W ⊆ λcΩ ⊕ W ⊆ cΩ`` when ``c(1 − λ) q_i ≥ h(W, p_i)`` for Ω's rows."""
    hP = F.support(P)
    if rows.size:  # the constraints' shape, bounded by a wide hull of F
        hP = hP * 10.0 / max(float(F.support(rows).max()), 1e-300)
        X0 = HPolytope(np.vstack([rows, P]), np.concatenate([np.ones(len(rows)), hP]))
    else:
        X0 = HPolytope(P, hP)
    omega, lam = contractive_normals(A_K, X0, max_facets, name)
    c = float(np.max(W.support(omega.A) / ((1.0 - lam) * omega.b)))
    return omega, c * (1.0 + 1e-9)


def contractive_normals(A_K: np.ndarray, X0: HPolytope, max_facets: int, name: str
                        ) -> tuple[HPolytope, float]:
    """Facet normals of a λ-contractive polytope ``Ω`` (``A_K Ω ⊆ λΩ``, λ = (1 + ρ(A_K))/2):
    the maximal PI set of ``A_K/λ`` in ``X0`` (finitely determined since ``A_K/λ`` is
    Schur and X0 is bounded with 0 inside).

    On these normals an RPI set exists (``cΩ`` with ``c ≥ max_i h(W, p_i)/((1 − λ) q_i)``),
    so Trodden's LP on any template containing them is bounded.

    Raises
    ------
    AssumptionError
        If Ω has more than ``max_facets`` facets or is not found within the iteration budget.
    """
    from umpc_cli.core.linalg import spectral_radius
    from umpc_cli.core.sets.invariant import TooManyRows, max_pi
    from umpc_cli.errors import NotConvergedError

    rho = spectral_radius(A_K)
    lam = (1.0 + rho) / 2.0
    why = f"a λ-contractive set (λ = {lam:.4g})"
    try:
        omega = max_pi(A_K / lam, X0, max_iter=500, name=f"{name} template",
                       max_facets=max_facets, max_rows=ROWS_PER_FACET * max_facets)
    except TooManyRows as exc:
        omega, have = None, exc.message.split(": ", 1)[1]
    except NotConvergedError:
        omega, have = None, "not finitely determined"
    if omega is None or omega.set.n_facets > max_facets:
        have = have if omega is None else f"{omega.set.n_facets} facets"
        raise AssumptionError(
            f"{name}: no RPI template set on ≤ {max_facets} normals was found: the Trodden LP "
            f"is unbounded on the default normals and {why} has {have}; raise "
            "controller.options.max_facets", check=f"{name} template within max_facets",
            field="controller.options.max_facets")
    return omega.set, lam


def certified(A_K: np.ndarray, R: HPolytope, W: ConvexSet | None,
              tol: Tolerances = DEFAULT_TOLERANCES) -> tuple[HPolytope, float]:
    """``R`` (or ``θR``, θ slightly > 1, or ``R`` shifted by ``t``) with a nonnegative RPI
    certificate margin where a rounding-level repair gives one.

    If the fresh per-facet LPs find margins ``b_i − h(R, A_Kᵀa_i) − h(W, a_i) ≥ −τ`` with
    ``τ`` a rounding-level defect, ``θR`` with ``θ = max_i d_i / (d_i − τ)`` (``d_i =
    h(W, a_i) > 0``) has margin ``≥ 0``: ``θ(b − h(R, ·)) − d ≥ θ(d − τ) − d ≥ 0``.
    Facets with ``d_i ≤ τ`` (a flat W = E D, normals ⊥ range E) cannot be repaired so;
    there ``R_t = {x : Ax ≤ b + t·v}`` is tried with ``v = (I − Λ)⁻¹1`` (:func:`_perron_shift`):
    ``h(R_t, A_Kᵀa_i) ≤ h(R, A_Kᵀa_i) + t·λ_iᵀv``, so every margin grows by
    ``t(v − Λv)_i = t``. Each candidate is kept only if the independent certificate gives
    it a margin ``≥ 0``.
    """
    cert = certify_rpi(A_K, R, W)
    worst = cert.worst
    if worst >= 0 or W is None:
        return R, worst
    d = W.support(R.A)
    tau = -worst * (1.0 + 1e-3) + 1e-12
    if np.all(d > tau):
        theta = float(np.max(d / (d - tau)))
        R2 = HPolytope(R.A, theta * R.b)
        return R2, certify_rpi(A_K, R2, W).worst
    scale = max(1.0, float(np.abs(R.b).max()))
    v = _perron_shift(A_K, R, tol)
    for t in (10.0 * tau, 1e3 * tau, 1e-9 * scale, 1e-7 * scale):
        R2 = HPolytope(R.A, R.b + t * v)
        m2 = certify_rpi(A_K, R2, W).worst
        if m2 >= 0:
            return R2, m2
    return R, worst  # not repairable at rounding level: the caller's check reports it


def _perron_shift(A_K: np.ndarray, R: HPolytope, tol: Tolerances) -> np.ndarray:
    """``v = (I − Λ)⁻¹1 / max`` with ``Λ`` the multipliers of ``h(R, A_Kᵀa_i)`` (rows):
    positive where ``ρ(Λ) < 1``; the all-ones direction where it cannot be formed."""
    lp = PolytopeLP(R.A, R.b, tol=tol)
    PA = R.A @ A_K
    r = R.A.shape[0]
    Lam = np.zeros((r, r))
    for i in range(r):
        res = lp.maximize(PA[i])
        if not res.ok:
            return np.ones(r)
        Lam[i] = _multipliers(R.A, R.b, res, PA[i])
    try:
        v = np.linalg.solve(np.eye(r) - Lam, np.ones(r))
    except np.linalg.LinAlgError:
        return np.ones(r)
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        return np.ones(r)
    return v / float(v.max())


def adaptive_ppi(A_K: np.ndarray, E: ConvexSet, rows: np.ndarray, *,
                 max_facets: int = DEFAULT_MAX_FACETS, rtol: float = DEFAULT_RTOL,
                 max_rounds: int = 4, tol: Tolerances = DEFAULT_TOLERANCES, name: str = "R",
                 progress: Progress | None = None) -> tuple[TroddenResult, TemplateRPI]:
    """The PPI polytope ``R^ε(q*)`` of ch. 4 (RPI for ``w ∈ E``, the Chebyshev ellipsoid)
    on normals chosen adaptively (:func:`template_rpi`): bounded by construction, refined
    until its support exceeds that of the minimal RPI set of E by at most ``rtol``
    (relative, on the candidate directions) or ``max_facets`` is reached.

    The minimal RPI set of E is steered by ``⊕_{j<s} A_Kʲ E`` with ``‖A_Kˢ‖₂ ≤ 10⁻³`` (an
    inner approximation: the excess it reports is, if anything, overstated).
    """
    from umpc_cli.core.sets.basic import reachable_set

    s, M = 1, A_K.copy()
    while s < 500 and np.linalg.norm(M, 2) > 1e-3:
        M = M @ A_K
        s += 1
    F = reachable_set(A_K, E, s)
    t = template_rpi(A_K, E, F, rows, max_facets=max_facets, rtol=rtol,
                     max_rounds=max_rounds, tol=tol, name=name, progress=progress)
    d = E.support(t.set.A)
    return TroddenResult(t.set, t.set.b, t.set.b - d, d, 0), t
