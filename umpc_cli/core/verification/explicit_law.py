"""Verification of an explicit law before it is published, independent of its enumeration.

The law is a list of regions ``R_k = {θ : A_k θ ≤ b_k}`` with ``d = D_k θ + e_k`` and the
active set 𝒜_k it came from, for the parametric QP

    min_d ½dᵀHd + (Fθ)ᵀd   s.t.   G d ≤ h − G_θ θ      (H ≻ 0).

Exact checks (every point of every region, by LP):

* ``KKT law``: the published law satisfies the KKT equations of 𝒜_k — stationarity
  ``H d + Fθ + G_𝒜ᵀ λ_𝒜 = 0`` with multipliers fitted to it, and ``G_𝒜 d = h_𝒜 − G_θ𝒜 θ``
  — as affine identities in θ, to τ relative (:func:`kkt_residual`);
* ``region ⊆ critical region``: over ``R_k`` the published law keeps every constraint
  and those multipliers keep their sign, each row ``yᵀθ ≤ c`` (``y = G_i D + G_θi``,
  ``c = h_i − G_i e``; ``y = −L_j``, ``c = l_j``) to
  ``max_θ∈R_k yᵀθ − c ≤ τ (1 + |c| + ‖y‖₁ ‖θ‖_∞)`` (the size of the row's terms on the
  region's box; a multiplier row to τ·cond(G_𝒜 H^(-1/2)), the accuracy to which a
  multiplier of nearly dependent rows is determined), by certified upper bounds of the LP values
  (weak duality: :func:`~umpc_cli.core.sets.lp.certified_max`). With stationarity by
  construction these are the KKT conditions, so on ``R_k`` the law *is* the QP's unique
  optimizer (up to τ), and no region reaches outside the feasible parameter set.

Sampled checks (``samples`` points i.i.d. uniform on the bounding box of the feasible
parameter set, ``samples // 2`` hit-and-run points of the feasible set, which reach it
where the box's points are rare (high dimension), and every region's Chebyshev centre;
the QP solved by DAQP — not the enumeration's proxsuite — and its answer KKT-checked):

* ``coverage``: every feasible point lies in a region. With ``n_f`` i.i.d. uniform
  feasible points all covered, the uncovered part of the feasible set has volume fraction
  ``≤ ln(1/δ) / n_f`` with confidence ``1 − δ`` (δ = 10⁻³), reported (from the box's
  points if at least 100 are feasible, else from the hit-and-run points, then only
  approximately i.i.d.);
* ``partition``: no sample lies strictly inside two regions (interiors disjoint);
* ``law = QP``: at every covered point the law's optimizer equals DAQP's to
  ``1e-9 (1 + |d|)``;
* ``outside``: no infeasible sample lies in a region.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.sets.lp import ChordLP, PolytopeLP, certified_max
from umpc_cli.core.sets.sampling import hit_and_run, parameter_box
from umpc_cli.core.solvers.kkt import KKTChecker
from umpc_cli.errors import SolverError

if TYPE_CHECKING:  # the regions verified: active set, rows, law, Chebyshev centre
    from umpc_cli.core.solvers.mpqp import CriticalRegion as Region

LAW_TOL = 1e-9
"""τ: constraint excess (relative to ``1 + |h_i|``) and multiplier deficit allowed."""
QP_TOL = 1e-9
"""Agreement of the law with an independent QP solve, relative to ``1 + |d|``."""
CONFIDENCE_DELTA = 1e-3
"""δ of the coverage statement."""
INTERIOR = 1e-7
"""A sample is strictly inside a region when every row holds with this (relative) room."""


@dataclass(frozen=True)
class LawCheck:
    name: str
    ok: bool
    detail: str


@dataclass(frozen=True)
class LawVerification:
    """The checks (module docstring) and what they cost."""

    checks: tuple[LawCheck, ...]
    regions: int
    samples: int
    feasible_samples: int
    uncovered_fraction_bound: float
    lps: int
    seconds: float
    worst: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def failed(self) -> LawCheck | None:
        return next((c for c in self.checks if not c.ok), None)

    def as_dict(self) -> dict:
        return {
            "ok": self.ok,
            "checks": [{"name": c.name, "ok": c.ok, "detail": c.detail} for c in self.checks],
            "regions": self.regions,
            "samples": self.samples,
            "feasible_samples": self.feasible_samples,
            "uncovered_fraction_bound": self.uncovered_fraction_bound,
            "confidence": 1.0 - CONFIDENCE_DELTA,
            "lps": self.lps,
            "seconds": self.seconds,
            "worst": dict(self.worst),
        }


def kkt_residual(H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray,
                 G_p: np.ndarray, active: tuple[int, ...], D: np.ndarray, e: np.ndarray
                 ) -> tuple[float, np.ndarray, np.ndarray]:
    """How far the law ``d = Dθ + e`` is from the KKT equations of its active set 𝒜, and
    the multipliers it implies.

    The multipliers ``λ_𝒜 = Lθ + l`` are fitted to stationarity by least squares,
    ``G_𝒜ᵀ [L l] = −[H D + F, H e]``; returned are the larger relative residual of
    stationarity and of the active rows ``G_𝒜 d = h_𝒜 − G_θ𝒜 θ`` (both as affine
    functions of θ, relative to the size of their terms), and ``(L, l)``. A backward error:
    it stays at rounding level where 𝒜's rows are nearly dependent and the law's entries
    themselves are only known to ``cond · ε``.
    """
    a = list(active)
    S = np.hstack([H @ D + F, (H @ e)[:, None]])
    size_s = 1.0 + max(np.abs(H @ D).max(initial=0.0), np.abs(F).max(initial=0.0),
                       np.abs(H @ e).max(initial=0.0))
    if not a:
        return float(np.abs(S).max(initial=0.0) / size_s), np.zeros((0, F.shape[1])), np.zeros(0)
    GA = G[a]
    Ll = np.linalg.lstsq(GA.T, -S, rcond=None)[0]
    stat = S + GA.T @ Ll
    act = np.hstack([GA @ D + G_p[a], (GA @ e - h[a])[:, None]])
    size_a = 1.0 + max(np.abs(GA @ D).max(), np.abs(G_p[a]).max(), np.abs(h[a]).max())
    res = max(np.abs(stat).max() / (size_s + np.abs(GA.T @ Ll).max()),
              np.abs(act).max() / size_a)
    return float(res), Ll[:, :-1], Ll[:, -1]


def verify_law(H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray, G_p: np.ndarray,
               regions: Sequence[Region], *, samples: int = 4000, seed: int = 0,
               box: tuple[np.ndarray, np.ndarray] | None = None) -> LawVerification:
    """Verify the regions and laws of an explicit solution (module docstring)."""
    t0 = time.perf_counter()
    checks: list[LawCheck] = []
    law_err, excess, deficit, lps = _exact(H, F, G, h, G_p, regions)
    checks.append(LawCheck(
        "KKT law", law_err[0] <= LAW_TOL,
        f"KKT equations of each region's active set: worst relative residual {law_err[0]:.2g}"
        + ("" if law_err[0] <= LAW_TOL else f" (region {law_err[1]})")))
    worst_excess = max(excess[0], deficit[0])
    where = excess if excess[0] >= deficit[0] else deficit
    checks.append(LawCheck(
        "region ⊆ critical region", worst_excess <= LAW_TOL,
        f"over every region (LP bounds), constraint excess ≤ {max(excess[0], 0):.2g} and "
        f"multiplier deficit ≤ {max(deficit[0], 0):.2g} (allowed {LAW_TOL:g})"
        + ("" if worst_excess <= LAW_TOL else f"; worst in region {where[1]}")))
    if box is None:
        box = parameter_box(G, h, G_p)
    if box is None:
        box = _region_box(regions)
    sampled = _sampled(H, F, G, h, G_p, regions, box, samples, seed)
    checks += sampled.checks
    return LawVerification(
        tuple(checks), len(regions), samples, sampled.feasible,
        sampled.bound, lps, time.perf_counter() - t0,
        {"law": law_err[0], "excess": excess[0], "deficit": deficit[0],
         "qp": sampled.qp_err})


def _exact(H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray, G_p: np.ndarray,
           regions: Sequence[Region]
           ) -> tuple[tuple[float, int], tuple[float, int], tuple[float, int], int]:
    """Worst law difference, constraint excess and multiplier deficit, each with its region
    (−1 if none), and the number of LPs."""
    law_err, excess, deficit = (-np.inf, -1), (-np.inf, -1), (-np.inf, -1)
    lps = 0
    for k, r in enumerate(regions):
        D, e = r.D, r.e
        err, L, l = kkt_residual(H, F, G, h, G_p, r.active, D, e)
        if err > law_err[0]:
            law_err = (err, k)
        # rows y θ ≤ c that must hold on the region: primal (G D + G_θ) θ ≤ h − G e,
        # dual −L θ ≤ l; measured relative to 1 + |h_i| and 1
        Y = np.vstack([G @ D + G_p, -L])
        c = np.concatenate([h - G @ e, l])
        plp = PolytopeLP(r.A, r.b, vertices=False)
        lo, hi = _box(plp)
        reach = np.abs(Y).sum(axis=1) * float(np.abs(np.r_[lo, hi]).max())
        scale = 1.0 + np.abs(c) + np.where(np.isfinite(reach), reach, 0.0)
        lps += 2 * r.A.shape[1]
        with np.errstate(invalid="ignore"):  # 0 · inf on an unbounded region's box
            box_max = np.where(Y == 0.0, 0.0, np.maximum(Y * lo, Y * hi)).sum(axis=1)
        todo = np.flatnonzero(box_max > c)
        vals = box_max.copy()
        for i in todo:
            vals[i] = certified_max(plp, r.A, r.b, Y[i], lo, hi, what=f"region {k}")
        lps += todo.size
        v = (vals - c) / scale
        n_primal = G.shape[0]
        if n_primal and (w := float(v[:n_primal].max())) > excess[0]:
            excess = (w, k)
        # a multiplier of nearly dependent active rows is known to cond(B) ε only
        # (B = G_𝒜 H^(-1/2)): its sign is checked to that accuracy; the optimizer itself
        # is checked to LAW_TOL against DAQP below, and primal rows always to LAW_TOL
        if len(l) and (w := float(v[n_primal:].max()) / _cond(H, G[list(r.active)])
                       ) > deficit[0]:
            deficit = (w, k)
    return law_err, excess, deficit, lps


def _cond(H: np.ndarray, GA: np.ndarray) -> float:
    """``max(1, cond(G_𝒜 H^(-1/2)))``."""
    w, V = np.linalg.eigh(H)
    B = GA @ (V / np.sqrt(w)) @ V.T
    sv = np.linalg.svd(B, compute_uv=False)
    return max(1.0, float(sv[0] / sv[-1])) if sv[-1] > 0 else np.inf


def _box(plp: PolytopeLP) -> tuple[np.ndarray, np.ndarray]:
    """The region's bounding box (inflated by 1e-9 relative, as the certified bounds)."""
    try:
        return plp._box("explicit law: region bounding box")
    except SolverError:  # unbounded region: every row goes to its LP
        n = plp.dim
        return np.full(n, -np.inf), np.full(n, np.inf)


def _region_box(regions: Sequence[Region]) -> tuple[np.ndarray, np.ndarray]:
    """A box around the regions' Chebyshev centres, widened by 30 % (unbounded feasible set)."""
    C = np.vstack([r.centre for r in regions])
    lo, hi = C.min(axis=0), C.max(axis=0)
    pad = 0.3 * (hi - lo) + 1e-3 * (1.0 + np.abs(C).max())
    return lo - pad, hi + pad


@dataclass
class _Sampled:
    checks: list[LawCheck]
    feasible: int
    bound: float
    qp_err: float


class _Locator:
    """Vectorized membership of many points in all regions: the largest relative row
    value of every region at every point (≤ 0 inside)."""

    def __init__(self, regions: Sequence[Region]) -> None:
        self.A = np.vstack([r.A for r in regions])
        self.b = np.concatenate([r.b for r in regions])
        self.scale = 1.0 + np.abs(self.b)
        sizes = [r.A.shape[0] for r in regions]
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)

    def margins(self, P: np.ndarray) -> np.ndarray:
        """(points, regions): max over each region's rows of ``(aᵀθ − b)/(1 + |b|)``."""
        V = (P @ self.A.T - self.b) / self.scale
        return np.maximum.reduceat(V, self.starts, axis=1)


def _sampled(H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray, G_p: np.ndarray,
             regions: Sequence[Region], box: tuple[np.ndarray, np.ndarray], samples: int,
             seed: int) -> _Sampled:
    """The sampled checks at ``samples`` i.i.d. points of the box, ``samples // 2``
    hit-and-run points of the feasible set and every region's centre."""
    lo, hi = box
    rng = np.random.default_rng(seed)
    P_box = rng.uniform(lo, hi, size=(samples, lo.size))
    P_hr = hit_and_run(G, h, G_p, samples // 2, rng)
    centres = np.vstack([r.centre for r in regions]) if regions else np.zeros((0, lo.size))
    pts = np.vstack([P_box, P_hr, centres])
    kind = np.repeat([0, 1, 2], [len(P_box), len(P_hr), len(centres)])
    loc = _Locator(regions) if regions else None
    chk = KKTChecker(H, np.zeros((0, H.shape[0])), G)
    none_l = np.full(G.shape[0], -np.inf)
    feasible_at = _Feasibility(G)
    feasible = np.zeros(3, dtype=int)
    uncovered = np.zeros(3, dtype=int)
    outside = overlap = unsolved = wrong = 0
    first: dict[str, np.ndarray] = {}
    qp_err = 0.0
    block = max(1, 2_000_000 // max(1, loc.A.shape[0] if loc else 1))
    for j, theta in enumerate(pts):
        if j % block == 0:  # margins of a block of points at once (memory ~16 MB)
            margins = (loc.margins(pts[j:j + block]) if loc is not None
                       else np.full((min(block, len(pts) - j), 0), np.inf))
        mj = margins[j % block]
        u = h - G_p @ theta
        x, lam = _daqp(H, F @ theta, G, u)
        inside = np.flatnonzero(mj <= LAW_TOL)
        if x is None and not feasible_at(u):
            if inside.size and mj.min() < -INTERIOR:
                outside += 1
                first.setdefault("outside", theta)
            continue
        if x is None or max(chk.residuals(F @ theta, np.zeros(0), none_l, u, x, np.zeros(0),
                                          lam)) > 1e-9:
            unsolved += 1
            continue
        feasible[kind[j]] += 1
        if not inside.size:
            uncovered[kind[j]] += 1
            first.setdefault("coverage", theta)
            continue
        if np.count_nonzero(mj < -INTERIOR) > 1:
            overlap += 1
            first.setdefault("partition", theta)
        k = int(inside[np.argmin(mj[inside])])
        d = regions[k].D @ theta + regions[k].e
        err = float(np.abs(d - x).max() / (1.0 + np.abs(x).max()))
        qp_err = max(qp_err, err)
        if err > QP_TOL:
            wrong += 1
            first.setdefault("law = QP", theta)

    def at(name: str) -> str:
        return "" if name not in first else " (first at θ = " + np.array2string(
            first[name], precision=6, separator=", ") + ")"

    # the volume statement needs i.i.d. uniform points: the box's feasible ones if there
    # are enough, else the hit-and-run points (approximately uniform on the feasible set)
    iid = feasible[0] >= 100 or feasible[1] == 0
    n_f = int(feasible[0] if iid else feasible[1])
    bound = float(np.log(1.0 / CONFIDENCE_DELTA) / n_f) if n_f else 1.0
    law = "i.i.d. uniform" if iid else "hit-and-run (approximately uniform)"
    n_unc = int(uncovered.sum())
    checks = [
        LawCheck("coverage", n_unc == 0 and feasible[:2].sum() > 0,
                 f"{int(feasible[:2].sum()) - int(uncovered[:2].sum())} of "
                 f"{int(feasible[:2].sum())} feasible samples ({samples} uniform on the "
                 f"feasible set's bounding box, {len(P_hr)} hit-and-run) and "
                 f"{int(feasible[2]) - int(uncovered[2])} of {len(centres)} region centres "
                 "lie in a region" + at("coverage")
                 + ("" if n_unc or not n_f else f"; uncovered volume fraction ≤ {bound:.2g} "
                    f"at {100 * (1 - CONFIDENCE_DELTA):g} % confidence ({n_f} {law} "
                    "points)")),
        LawCheck("partition", overlap == 0,
                 f"{overlap} point(s) strictly inside two regions" + at("partition")),
        LawCheck("law = QP", wrong == 0,
                 f"law vs. DAQP's QP solution at {int(feasible.sum() - uncovered.sum())} "
                 f"points: worst {qp_err:.2g} (allowed {QP_TOL:g}), {wrong} beyond"
                 + at("law = QP")),
        LawCheck("outside", outside == 0,
                 f"{outside} infeasible point(s) inside a region" + at("outside")),
        LawCheck("samples solved", unsolved <= len(pts) // 1000,
                 f"{unsolved} of {len(pts)} QP solves not KKT-checked (DAQP)"),
    ]
    return _Sampled(checks, n_f, bound, qp_err)


def _daqp(H: np.ndarray, f: np.ndarray, G: np.ndarray, u: np.ndarray
          ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The QP's solution and multipliers by DAQP (a dual active-set solver independent of
    the enumeration's proxsuite); ``(None, None)`` unless DAQP reports optimal."""
    import daqp

    x, _, flag, info = daqp.solve(H, f, G, u, primal_tol=1e-12)
    if flag != 1:
        return None, None
    return np.asarray(x, dtype=float), np.asarray(info["lam"], dtype=float)


class _Feasibility:
    """Whether ``{d : G d ≤ u}`` is nonempty, by HiGHS (warm-started): DAQP's "infeasible"
    is confirmed by a second solver before a point counts as outside the feasible set."""

    def __init__(self, G: np.ndarray) -> None:
        self._lp = ChordLP(G, np.zeros(G.shape[0]), cap=1.0)

    def __call__(self, u: np.ndarray) -> bool:
        return self._lp.chord(u) is not None
