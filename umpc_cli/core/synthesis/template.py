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
from umpc_cli.core.sets.polytope import HPolytope, remove_redundancy
from umpc_cli.core.synthesis.ppi import trodden_lp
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
    out = list(unit_rows(P))
    for c in unit_rows(C):
        if not out or float(np.max(np.asarray(out) @ c)) < 1.0 - cos_tol:
            out.append(c)
    return np.asarray(out)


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

    Raises
    ------
    AssumptionError
        ``check=f"{name} template within max_facets"`` if no RPI set exists on any template
        of ``max_facets`` normals that this procedure tries (the LP stays unbounded).
    """
    n = A_K.shape[0]
    if max_facets < 2 * n:
        raise AssumptionError(f"{name}: max_facets = {max_facets} < 2n = {2 * n}: a bounded "
                              "template needs at least ±e_i", check=f"{name} template within "
                              "max_facets", field="controller.options.max_facets")
    P = base_normals(n, rows, W, max_facets, A_K)
    layer = P
    res = None
    while res is None:
        try:
            res = trodden_lp(A_K, P, W.support(P), tol=tol, name=name)
        except AssumptionError:
            layer = unit_rows(layer @ A_K)
            grown = add_new(P, layer)
            if grown.shape[0] == P.shape[0] or P.shape[0] >= max_facets:
                raise AssumptionError(
                    f"{name}: no RPI template set on ≤ {max_facets} normals was found (the "
                    "Trodden LP stays unbounded); raise controller.options.max_facets",
                    check=f"{name} template within max_facets",
                    field="controller.options.max_facets") from None
            P = grown[:max_facets]
            if progress is not None:
                progress(f"{name}: template unbounded, {P.shape[0]} normals")
    R = res.R
    excess, rounds = np.inf, 0
    pairs = pair_directions(n)
    for rounds in range(1, max_rounds + 1):
        cand = add_new(np.zeros((0, n)), np.vstack([R.A @ A_K, -(R.A @ A_K), pairs]))
        fresh = np.max(cand @ R.A.T, axis=1) < 1.0 - 1e-6
        cand = cand[fresh]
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
        order = np.argsort(-rel)
        pick = order[: min(room, max(n, room // 2))]
        pick = pick[rel[pick] > rtol]
        P = add_new(R.A, cand[pick])[:max_facets]
        res = trodden_lp(A_K, P, W.support(P), tol=tol, name=name)
        R = res.R
        if progress is not None:
            progress(f"{name}: refinement round {rounds}, {R.n_facets} normals, "
                     f"excess {excess:.3g}")
    R = remove_redundancy(R, tol)
    R, margin = certified(A_K, R, W, tol)
    return TemplateRPI(R, margin, excess, rounds, int(P.shape[0]))


def certified(A_K: np.ndarray, R: HPolytope, W: ConvexSet | None,
              tol: Tolerances = DEFAULT_TOLERANCES) -> tuple[HPolytope, float]:
    """``R`` (or ``θR``, θ slightly > 1) with a nonnegative RPI certificate margin.

    If the fresh per-facet LPs find margins ``b_i − h(R, A_Kᵀa_i) − h(W, a_i) ≥ −τ`` with
    ``τ`` a rounding-level defect, ``θR`` with ``θ = max_i d_i / (d_i − τ)`` (``d_i =
    h(W, a_i) > 0``) has margin ``≥ 0``: ``θ(b − h(R, ·)) − d ≥ θ(d − τ) − d ≥ 0``.
    """
    cert = certify_rpi(A_K, R, W)
    worst = cert.worst
    if worst >= 0 or W is None:
        return R, worst
    d = W.support(R.A)
    tau = -worst * (1.0 + 1e-3) + 1e-12
    if np.any(d <= tau):
        return R, worst  # cannot be repaired by scaling; the caller's check reports it
    theta = float(np.max(d / (d - tau)))
    R2 = HPolytope(R.A, theta * R.b)
    return R2, certify_rpi(A_K, R2, W).worst
