"""The worst-case iteration count of DAQP's dual active-set method on the exported LDP.

The complexity certification of Arnström & Axehill (*A unifying complexity certification
framework for active-set methods for convex quadratic programming*, IEEE TAC 2022; for
DAQP, Arnström, Bemporad & Axehill 2022, §V): from a fixed start (here the empty working
set, the start the C step uses) the method's path depends on the parameter θ only through
signs and comparisons of functions that are affine in θ on each set of parameters sharing
the path so far. The feasible parameter set is partitioned along the iterations:

* the constrained stationary point of working set W is ``λ*(θ) = −(M_W M_Wᵀ)⁻¹ c_W(θ)``;
  where a component is below ``−dual_tol`` a constraint is removed (the ratio test picks
  which; where several are blocking at once the partition follows *each* of them, an
  over-approximation: the count stays an upper bound but is then not called exact);
* where ``λ* ≥ 0`` the most violated constraint ``j = argmin (c_j − M_j w)``, ``w = −M_Wᵀ
  λ*`` (violation below ``−primal_tol σ_j``) is added — a split by affine inequalities;
  where none is violated the path ends, after ``k`` iterations (``k + 1`` where DAQP's
  LDL pivots are below ``refactor_tol`` and it refactors once, as ``daqp_ldp`` does).

Every set is kept only if it meets the feasible parameter set ``{θ : ∃d, G d ≤ g + E θ}``
with a ball of radius above :data:`MIN_RADIUS` (an LP in (θ, d)). The largest k over the
leaves is the certified worst case; it is called exact only where it is *attained*: the
reference method, run at the centre of the worst leaf's ball, counts it there (else the
partition modelled that path pessimistically, and the count is called a bound). A working
set that becomes singular, or a budget (nodes, seconds) that runs out, ends the
certification without a certificate; then only the *empirical* maximum over sampled
feasible parameters is reported, as what it is.

:func:`dual_active_set` runs the same method at one θ (the reference the partition and
the C solver are tested against).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from umpc_cli.core.sets.lp import solve_lp
from umpc_cli.core.solvers.ldp import DenseLDP
from umpc_cli.core.status import SolveStatus

PRIMAL_TOL = 1e-6
DUAL_TOL = 1e-12
SING_TOL = 3.7e-11
REFACTOR_TOL = 1e-9
ZERO_TOL = 1e-11
"""DAQP 0.11.0's defaults (``constants.h``), which the exported C step uses."""
EMPIRICAL_MARGIN = 2
MIN_RADIUS = 1e-7
"""Sets of parameters holding no ball of this radius are not followed (measure zero)."""


@dataclass
class IterationCertificate:
    """What is known of DAQP's iteration count on the feasible parameter set.

    ``method``: ``"exact"`` (the partition followed every path: ``worst_case`` is the
    maximum), ``"bound"`` (the partition followed several candidates of a ratio test:
    ``worst_case`` is an upper bound) or ``"empirical"`` (no certificate: ``worst_case``
    is None, ``empirical_max`` is the largest count met at ``samples`` points).
    """

    method: str
    worst_case: int | None
    empirical_max: int
    samples: int
    leaves: int = 0
    nodes: int = 0
    lps: int = 0
    relaxed_ratio_tests: int = 0
    singular_steps: int = 0
    seconds: float = 0.0
    reason: str | None = None
    histogram: dict[int, int] = field(default_factory=dict)
    witness: np.ndarray | None = None
    """A parameter p inside the worst leaf of the partition (its Chebyshev centre)."""
    witness_count: int | None = None
    """The reference method's count at ``witness``: ``worst_case`` when the bound is
    attained (then it is exact), less when the partition over-approximates."""

    @property
    def limit(self) -> int:
        """The iteration limit the C step passes DAQP (``UMPC_MAX_ITERATIONS``): the
        certified count, else (no certificate) :data:`EMPIRICAL_MARGIN` times the largest
        sampled count, so that a parameter needing a little more than the samples showed
        is still solved (beyond it the fallback applies)."""
        if self.worst_case is not None:
            return self.worst_case
        return EMPIRICAL_MARGIN * max(self.empirical_max, 1)

    def as_dict(self) -> dict[str, Any]:
        words = {
            "exact": "exact: the feasible parameter set partitioned along DAQP's iterations "
                     "(Arnström & Axehill's complexity certification), every path followed, "
                     "and the worst case attained (the reference method counts it at the "
                     "worst leaf's centre, attained_at)",
            "bound": "upper bound: the same partition, following every blocking candidate "
                     "where a ratio test had several, or modelling a refactorization or "
                     "singular step more pessimistically than DAQP takes it (the reference "
                     "method counts less at the worst leaf's centre: see reason)",
            "empirical": "not a certificate: the largest count met at sampled feasible "
                         "parameters (the partition did not finish: see reason)",
        }
        return {"method": self.method, "description": words[self.method],
                "worst_case_iterations": self.worst_case,
                "empirical_max_iterations": self.empirical_max, "samples": self.samples,
                "leaves": self.leaves, "nodes": self.nodes, "lps": self.lps,
                "relaxed_ratio_tests": self.relaxed_ratio_tests,
                "singular_steps": self.singular_steps, "seconds": self.seconds,
                "reason": self.reason, "start": "empty working set (cold start)",
                "attained_at": None if self.witness is None else self.witness.tolist(),
                "count_at_attained_at": self.witness_count,
                "iteration_limit": self.limit,
                "tolerances": {"primal": PRIMAL_TOL, "dual": DUAL_TOL, "singular": SING_TOL,
                               "refactor": REFACTOR_TOL}}


def _pivots(MW: np.ndarray) -> np.ndarray:
    """LDL pivots of ``M_W M_Wᵀ`` in working-set order (squared distances of each row
    from the span of the rows before it)."""
    if MW.shape[0] == 0:
        return np.ones(0)
    _, R = np.linalg.qr(MW.T, mode="reduced")
    piv = np.diag(R) ** 2
    return np.r_[piv, np.zeros(MW.shape[0] - piv.size)]  # rows beyond the dimension


def dual_active_set(ldp: DenseLDP, c: np.ndarray, limit: int = 10_000
                    ) -> tuple[str, int, tuple[int, ...]]:
    """DAQP's dual active-set method (cold start) on ``min ½‖w‖² s.t. M w ≤ c``:
    ``(status, iterations, working set)``, status ``optimal``, ``infeasible`` or
    ``limit`` (DAQP's count: the loop passes, the last one finding the optimum)."""
    M, sig = ldp.M, ldp.scaling
    W: list[int] = []
    lam = np.zeros(0)
    repaired = False
    it = 0
    while it < limit - 1:
        it += 1
        MW = M[W]
        lam_star = -np.linalg.solve(MW @ MW.T, c[W]) if W else np.zeros(0)
        block = np.flatnonzero(lam_star < -DUAL_TOL)
        if block.size:
            ratio = lam[block] / (lam[block] - lam_star[block])
            i = int(block[np.argmin(ratio)])
            lam = lam + float(ratio.min()) * (lam_star - lam)
            del W[i]
            lam = np.delete(lam, i)
            continue
        w = -MW.T @ lam_star
        viol = c - M @ w
        viol[W] = np.inf
        bound = -PRIMAL_TOL * sig
        cand = np.flatnonzero(viol < bound)
        if cand.size == 0:
            if len(W) > 2 and not repaired and _pivots(MW).min() < REFACTOR_TOL:
                repaired = True
                continue
            return "optimal", it, tuple(W)
        j = int(cand[np.argmin(viol[cand])])
        if _pivots(M[W + [j]])[-1] < SING_TOL:
            # DAQP's singular step (the next iteration): along the null direction of
            # [M_W; M_j]ᵀ, scaled to 1 at j, the first multiplier to reach 0 leaves
            it += 1
            alpha = _null_direction(MW, M[j])
            block = np.flatnonzero(alpha < -ZERO_TOL)
            if block.size == 0:
                return "infeasible", it, tuple(W)
            ratio = lam_star[block] / -alpha[block]
            i = int(block[np.argmin(ratio)])
            del W[i]
            W.append(j)
            lam = np.append(np.delete(lam_star + float(ratio.min()) * alpha, i),
                            float(ratio.min()))
            continue
        W.append(j)
        lam = np.append(lam_star, 0.0)
    return "limit", limit, tuple(W)


def _null_direction(MW: np.ndarray, mj: np.ndarray) -> np.ndarray:
    """α with ``M_Wᵀ α + m_j = 0`` (m_j in the span of W's rows)."""
    if MW.shape[0] == 0:
        return np.zeros(0)
    return np.linalg.lstsq(MW.T, -mj, rcond=None)[0]


class _Partition:
    """The LPs of the partition (module docstring) in θ = p[cols]."""

    def __init__(self, ldp: DenseLDP, G: np.ndarray, g: np.ndarray, E: np.ndarray) -> None:
        self.ldp = ldp
        self.G, self.g, self.E = G, g, E
        self.lps = 0
        self.point: np.ndarray | None = None
        """θ at the centre of the last ball found."""

    def ball(self, A: np.ndarray, b: np.ndarray) -> float:
        """Radius (≤ 1) of the largest ball of θ in ``{A θ ≤ b}`` within the feasible
        parameter set; −1 if empty."""
        nt, nd = self.E.shape[1], self.G.shape[1]
        norms = np.linalg.norm(A, axis=1)
        rows = np.vstack([np.hstack([A, np.zeros((A.shape[0], nd)), norms[:, None]]),
                          np.hstack([-self.E, self.G, np.zeros((self.G.shape[0], 1))])])
        c = np.zeros(nt + nd + 1)
        c[-1] = 1.0
        self.lps += 1
        res = solve_lp(c, rows, np.concatenate([b, self.g]),
                       lower=np.r_[np.full(nt + nd, -np.inf), -1.0],
                       upper=np.r_[np.full(nt + nd, np.inf), 1.0], maximize=True,
                       presolve=False)
        if res.status is not SolveStatus.OPTIMAL:
            return -1.0
        self.point = res.x[:nt]
        return float(res.x[-1])

    def box(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of θ over ``{A θ ≤ b}`` within the feasible parameter set (infinite where
        unbounded); used to rule out candidates without one LP each."""
        nt, nd = self.E.shape[1], self.G.shape[1]
        rows = np.vstack([np.hstack([A, np.zeros((A.shape[0], nd))]),
                          np.hstack([-self.E, self.G])])
        rhs = np.concatenate([b, self.g])
        lo, hi = np.full(nt, -np.inf), np.full(nt, np.inf)
        for k in range(nt):
            for sign, out in ((1.0, lo), (-1.0, hi)):
                c = np.zeros(nt + nd)
                c[k] = sign
                self.lps += 1
                res = solve_lp(c, rows, rhs, presolve=False)
                if res.status is SolveStatus.OPTIMAL:
                    out[k] = res.x[k]
        return lo, hi


def _lower(a: np.ndarray, a0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Lower bounds of ``a θ + a0`` (rows of a) over the box ``lo ≤ θ ≤ hi``."""
    with np.errstate(invalid="ignore"):
        low = np.where(a > 0, a * lo, a * hi)
    low = np.where(a == 0, 0.0, low)
    return low.sum(axis=1) + a0


def certify_iterations(ldp: DenseLDP, cols: np.ndarray, G: np.ndarray, g: np.ndarray,
                       E: np.ndarray, samples: np.ndarray, *, max_seconds: float = 60.0,
                       max_nodes: int = 200_000, max_depth: int = 500
                       ) -> IterationCertificate:
    """Certify the worst-case iteration count (module docstring) over the feasible
    parameters of the QP ``G d ≤ g + E p``; ``samples`` are feasible parameters p (rows),
    whose counts give the empirical maximum (and must not exceed a certificate)."""
    t0 = time.perf_counter()
    counts = [dual_active_set(ldp, ldp.rhs(p))[1] for p in samples]
    emp = int(max(counts)) if counts else 0
    hist: dict[int, int] = {}
    for k in counts:
        hist[int(k)] = hist.get(int(k), 0) + 1
    cert = IterationCertificate("empirical", None, emp, len(counts), histogram=hist)
    Ct, c0 = ldp.C_p[:, cols], ldp.c0
    M, bound = ldp.M, -PRIMAL_TOL * ldp.scaling
    part = _Partition(ldp, G, g, E[:, cols])
    nt = cols.size
    stack: list[tuple[np.ndarray, np.ndarray, tuple[int, ...], int]] = [
        (np.zeros((0, nt)), np.zeros(0), (), 1)]
    worst, leaves, nodes, relaxed, singular = 0, 0, 0, 0, 0
    witness = None
    reason = None
    while stack:
        if time.perf_counter() - t0 > max_seconds or nodes >= max_nodes:
            reason = (f"budget: {nodes} sets of the partition followed in "
                      f"{time.perf_counter() - t0:.1f} s, {len(stack)} left")
            break
        A, b, W, k = stack.pop()
        nodes += 1
        if k > max_depth:
            reason = f"a path longer than {max_depth} iterations"
            break
        Wl = list(W)
        MW = M[Wl]
        lo, hi = part.box(A, b)
        if Wl:
            if _pivots(MW).min() < SING_TOL:
                reason = (f"a singular working set of {len(Wl)} rows on a path: DAQP's "
                          "steps there are not modelled")
                break
            Kinv = np.linalg.inv(MW @ MW.T)
            Lam, lam0 = -Kinv @ Ct[Wl], -Kinv @ c0[Wl]
            blocking = []
            maybe = np.flatnonzero(_lower(Lam, lam0, lo, hi) < -DUAL_TOL)
            for i in maybe:
                Ai = np.vstack([A, Lam[i]])
                bi = np.r_[b, -lam0[i] - DUAL_TOL]
                if part.ball(Ai, bi) > MIN_RADIUS:
                    blocking.append((i, Ai, bi))
            if len(blocking) > 1:
                relaxed += 1
            for i, Ai, bi in blocking:
                stack.append((Ai, bi, W[:i] + W[i + 1:], k + 1))
            A, b = np.vstack([A, -Lam]), np.r_[b, lam0]
            if blocking and part.ball(A, b) <= MIN_RADIUS:
                continue
            Wt, w0 = -MW.T @ Lam, -MW.T @ lam0
        else:
            Wt, w0 = np.zeros((M.shape[1], nt)), np.zeros(M.shape[1])
        Vt, v0 = Ct - M @ Wt, c0 - M @ w0  # violation c − M w, affine in θ
        free = np.setdiff1d(np.arange(M.shape[0]), Wl)
        maybe = free[_lower(Vt[free], v0[free], lo, hi) < bound[free]]
        cand = [j for j in maybe
                if part.ball(np.vstack([A, Vt[j]]), np.r_[b, bound[j] - v0[j]]) > MIN_RADIUS]
        rest = np.vstack([A, -Vt[free]]), np.r_[b, v0[free] - bound[free]]
        if part.ball(*rest) > MIN_RADIUS:
            leaves += 1
            extra = int(len(Wl) > 2 and _pivots(MW).min() < REFACTOR_TOL)
            if k + extra > worst or witness is None:
                worst, witness = max(worst, k + extra), part.point
        for j in cand:
            others = [q for q in cand if q != j]
            Aj = np.vstack([A, Vt[j], Vt[j] - Vt[others]]) if others else np.vstack([A, Vt[j]])
            bj = np.r_[b, bound[j] - v0[j], v0[others] - v0[j]]
            if part.ball(Aj, bj) <= MIN_RADIUS:
                continue
            if Wl and _pivots(M[Wl + [j]])[-1] < SING_TOL:
                singular += 1
                # the singular step: the multiplier of W first reaching 0 along the
                # (constant) null direction leaves; the ratios are affine in θ
                alpha = _null_direction(MW, M[j])
                block = np.flatnonzero(alpha < -ZERO_TOL)
                rate = (Lam[block] / -alpha[block, None], lam0[block] / -alpha[block])
                for q, i in enumerate(block):
                    Ai = np.vstack([Aj, rate[0][q] - np.delete(rate[0], q, axis=0)])
                    bi = np.r_[bj, np.delete(rate[1], q) - rate[1][q]]
                    if part.ball(Ai, bi) > MIN_RADIUS:
                        stack.append((Ai, bi, W[:i] + W[i + 1:] + (j,), k + 2))
                continue
            stack.append((Aj, bj, W + (j,), k + 1))
    cert.nodes, cert.lps, cert.seconds = nodes, part.lps, time.perf_counter() - t0
    cert.relaxed_ratio_tests, cert.singular_steps = relaxed, singular
    if reason is not None:
        cert.reason = reason
        return cert
    cert.method = "exact" if relaxed == 0 else "bound"
    cert.worst_case, cert.leaves = worst, leaves
    if witness is not None:
        p = np.zeros(ldp.C_p.shape[1])
        p[cols] = witness
        cert.witness = p
        cert.witness_count = dual_active_set(ldp, ldp.rhs(p))[1]
        if cert.witness_count == worst:
            cert.method = "exact"  # an upper bound that is attained
        elif cert.witness_count < worst:
            cert.method = "bound"
            cert.reason = (f"not attained at the worst leaf's centre: the reference method "
                           f"counts {cert.witness_count} there, the partition {worst} (its "
                           "model of that path is pessimistic, or the leaf thin)")
    if emp > worst or (cert.witness_count or 0) > worst:
        cert.method, cert.worst_case = "empirical", None
        cert.reason = (f"the partition's worst case {worst} is below a count of the "
                       f"reference method ({max(emp, cert.witness_count or 0)}): not "
                       "certified")
    return cert


def feasible_parameters(G: np.ndarray, g: np.ndarray, E: np.ndarray, count: int,
                        rng: np.random.Generator, *, box: float = 1e4) -> np.ndarray:
    """``count`` feasible parameters θ of ``G d ≤ g + E θ`` (rows), by hit-and-run in the
    polytope of (θ, d) (within ``|·| ≤ box``) from its Chebyshev centre, thinned to one
    point in ten; empty if that polytope is."""
    nt, nd = E.shape[1], G.shape[1]
    A = np.hstack([-E, G])
    A = np.vstack([A, np.eye(nt + nd), -np.eye(nt + nd)])
    b = np.concatenate([g, np.full(2 * (nt + nd), box)])
    norms = np.linalg.norm(A, axis=1)
    c = np.zeros(nt + nd + 1)
    c[-1] = 1.0
    res = solve_lp(c, np.hstack([A, norms[:, None]]), b,
                   lower=np.r_[np.full(nt + nd, -np.inf), 0.0], maximize=True)
    if res.status is not SolveStatus.OPTIMAL or res.x[-1] <= 0:
        return np.zeros((0, nt))
    y = res.x[:-1]
    out = np.empty((count, nt))
    for i in range(10 * count):
        u = rng.standard_normal(nt + nd)
        u /= np.linalg.norm(u)
        Au, slack = A @ u, b - A @ y
        with np.errstate(divide="ignore", invalid="ignore"):
            t = slack / Au
        hi = np.min(t[Au > 1e-14], initial=np.inf)
        lo = np.max(t[Au < -1e-14], initial=-np.inf)
        if np.isfinite(lo) and np.isfinite(hi) and hi > lo:
            y = y + rng.uniform(lo, hi) * u
        if i % 10 == 9:
            out[i // 10] = y[:nt]
    return out
