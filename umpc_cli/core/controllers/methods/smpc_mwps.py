"""Online ``smpc-mwps`` (thesis Algorithm 2), vectorized across missions.

At time k, for every mission with state s_k (remaining horizon L = N̄ − k):

1. k ≥ 1: Ŝ_k, the Monte Carlo estimate of P[s_{k+1..N̄} ∈ 𝕊 | s_k, π^{k−1}] (7.22) under
   the state-feedback reading a_t = ā_t^{k−1} + K(s_t − s̄_t^{k−1}) (papers.md §9): with
   e_k = s_k − s̄_k^{k−1}, a rollout is s_t = s̄_t^{k−1} + A_K^{t−k}e_k + ẽ_{t−k}, a box test;
   the target is ``S_k = γ_k Ŝ_k`` (S_0 at k = 0);
2. N_k from (7.25) (or the exact Campi–Garatti bound) with ε = 1 − S_k, d = d_k;
3. 𝓘 = row-wise maxima over N_k fresh scenarios, QP (7.26), apply a_k = ā_k (e_k = 0).

Pools (``mission.pools``): ``fixed`` (default) draws, for each step k, one estimation pool
and one scenario pool from streams fixed by the design seed (blocks
``SeedSequence(seed, spawn_key=(2³¹−1, k, purpose, block))``), the same for every mission:
the controller is then one deterministic policy (its random samples are part of the
design), missions are i.i.d. given it, and the exact Clopper–Pearson certificate holds for
that controller; results do not depend on chunking. ``per-mission`` draws every sample
from the mission's own
generator ``rngs[i]`` (missions independent: exact Clopper–Pearson certificates);
``shared`` draws one estimation pool and one scenario pool per step for each group of
``pool_batch`` consecutive missions (default 1000), from the generator of the group's first
mission (common random numbers: each mission's law is unchanged, but the missions of a group
are dependent, and results depend on the chunking unless chunks are multiples of
``pool_batch`` — not for certificates).

Per-step records for the lead (arrays (R, N̄), NaN/0 where not computed): ``S_hat``,
``S_lo``/``S_hi`` (99 % Clopper–Pearson of Ŝ_k), ``S_target`` (S_k), ``N_k``;
``profile`` holds seconds spent in estimation, scenarios and QPs.

Input, mixed and output rows (design ``rows``) enter (7.26) at offsets τ = 0..L−1,
tightened by the scenario maxima of ``(C_y + D_y K) ẽ_τ`` (ẽ_0 = 0), like the states.

If (7.26) is infeasible (or unsolved), the previous policy is kept (π^k = π^{k−1},
Corollary 7.2) and a_k = ā_k^{k−1} + K(s_k − s̄_k^{k−1}); at k = 0, a = K s_0.
"""

from __future__ import annotations

import time

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult, register_controller
from umpc_cli.core.solvers.batch import BatchQP
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.methods.smpc_mwps import HorizonQP
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.synthesis.scenario import (
    SortedPool,
    d_k,
    error_map,
    error_samples,
    prefix_tightening,
    project,
    sample_size,
)
from umpc_cli.core.verification.stats import clopper_pearson_vec
from umpc_cli.errors import BadInputError

_OPT = SolveStatus.OPTIMAL.code


class MwpsController(Controller):
    """Algorithm 2 for R missions at once (module docstring)."""

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        p, dat = design.problem, design.data
        self.opt, self.qps = dat["options"], dat["qps"]
        self.C, self.c, self.A_K, self.K = dat["C"], dat["c"], dat["A_K"], design.K
        self.rows = dat.get("rows")  # input, mixed and output rows of (7.26), or None
        # the scenarios tighten the state rows C and the stage rows η = C_y + D_y K at once
        self.C_t = self.C if self.rows is None else np.vstack([self.C, self.rows.eta])
        self.c_t = self.c if self.rows is None else np.concatenate(
            [self.c, np.zeros(self.rows.b.size)])
        self.dist = p.distribution
        self.n, self.m, self.Nb = p.n, p.m, self.opt.length
        self.batch = {L: BatchQP(2.0 * qp.H, qp.G if qp.G_y is None else np.vstack([qp.G, qp.G_y]),
                                 p.tolerances) for L, qp in self.qps.items()}
        self.emap = {L: error_map(self.A_K, L) for L in self.qps}
        self.AK_pow = np.stack([np.linalg.matrix_power(self.A_K, t) for t in range(self.Nb + 1)])
        self.dk = [d_k(self.Nb, k, self.n, self.m, self.opt.d_k) for k in range(self.Nb)]
        self._nk_cache: dict[tuple[float, int], int] = {}
        self.profile = {"estimate_s": 0.0, "scenarios_s": 0.0, "qp_s": 0.0}
        self._history: list[tuple[np.ndarray, ...]] = []
        self.seed = p.seed
        self._fixed_est: dict[int, SortedPool] = {}
        self._fixed_tight: dict[int, dict[int, np.ndarray]] = {}  # k → N → 𝓘 (L, rows)
        self._fixed_tops: dict[int, list[np.ndarray]] = {}  # k → each block's maximum
        # a fixed setpoint per mission: the cost (7.26a) on (s − x_s, ā − u_s)
        tr = dat.get("tracking")
        t = None if tr is None else tr.target(p.reference.r)
        self.x_s = np.zeros(self.n) if t is None else t.x_s
        self.u_s = np.zeros(self.m) if t is None else t.u_s

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001 - Sequence[Generator]
        if hasattr(self, "S_hat"):  # keep the records of earlier chunks for `stats`
            self._history.append((self.S_hat, self.S_lo, self.S_hi, self.S_target, self.N_k))
        R, Nb, n = len(X0), self.Nb, self.n
        self.rngs = rngs
        self.sbar = np.full((R, Nb + 1, n), np.nan)
        self.abar = np.zeros((R, Nb, self.m))
        self.S_hat, self.S_lo, self.S_hi, self.S_target = (np.full((R, Nb), np.nan)
                                                            for _ in range(4))
        self.N_k = np.zeros((R, Nb), dtype=np.int64)
        self.active: np.ndarray | None = None

    # --- steps 1-2: S_k and N_k --------------------------------------------------------

    def _draw_Hs(self, rng: np.random.Generator, count: int, L: int) -> np.ndarray:
        """``C ẽ`` of ``count`` fresh zero-start error rollouts, (count, L, n_c)."""
        W = self.dist.sample(rng, count * L).reshape(count, L, self.n)
        return project(error_samples(W, self.emap[L]), self.C)

    def _mission_Hs(self, idx: np.ndarray, counts: np.ndarray, L: int,
                    C: np.ndarray | None = None) -> np.ndarray:
        """Rollouts of missions ``idx``, each from its own generator, stacked (Σ counts, L,
        rows of C; default the state rows)."""
        W = np.concatenate([self.dist.sample(self.rngs[i], int(c) * L)
                            for i, c in zip(idx, counts, strict=True)])
        return project(error_samples(W.reshape(-1, L, self.n), self.emap[L]),
                       self.C if C is None else C)

    _BLOCK = 4096
    _POOL_KEY = 2**31 - 1

    def _fixed_block(self, k: int, purpose: int, block: int, rows: int | None = None
                     ) -> np.ndarray:
        """The first ``rows`` (default all 4096) rollouts ``ẽ`` (rows, L, n) of block
        ``block`` of step k's fixed pool: the block's disturbances are drawn whole (its
        stream), the rollouts formed for the rows asked only. Not kept (12.8 MB at L = 40,
        n = 10): what is kept is what they give (the pools' tightenings and sorted
        estimation pool)."""
        L = self.Nb - k
        rng = np.random.default_rng(np.random.SeedSequence(
            self.seed, spawn_key=(self._POOL_KEY, k, purpose, block)))
        W = self.dist.sample(rng, self._BLOCK * L).reshape(self._BLOCK, L, self.n)
        return error_samples(W[:rows], self.emap[L])

    def _fixed_samples(self, k: int, purpose: int, count: int) -> np.ndarray:
        """The first ``count`` fixed rollouts of step k (same for every mission and chunk)."""
        B = self._BLOCK
        blocks = -(-count // B)
        return np.concatenate([self._fixed_block(k, purpose, b, min(B, count - b * B))
                               for b in range(blocks)])

    def _fixed_tightening(self, k: int, counts: np.ndarray) -> dict[int, np.ndarray]:
        """𝓘 over the first N fixed scenarios of step k, for each N of ``counts``: the
        maximum of the projected blocks before N's block (each block's maximum kept) and of
        the first rows of its own, plus c_t — the rows of :func:`prefix_tightening` at N,
        without its (N_max, L, rows) prefix array (137 MB at N = 18 364, L = 39)."""
        B, C, c = self._BLOCK, self.C_t, self.c_t
        done = self._fixed_tight.setdefault(k, {})
        tops = self._fixed_tops.setdefault(k, [])
        missing = sorted({int(N) for N in counts} - done.keys())
        for b in sorted({(N - 1) // B for N in missing}):
            for j in range(len(tops), b):  # earlier blocks not seen yet
                tops.append(project(self._fixed_block(k, 1, j), C).max(axis=0))
            here = [N for N in missing if (N - 1) // B == b]
            P = project(self._fixed_block(k, 1, b, max(here) - b * B), C)
            if len(tops) == b and P.shape[0] == B:
                tops.append(P.max(axis=0))
            for N in here:
                top = P[:N - b * B].max(axis=0)
                if b:
                    top = np.maximum(np.max(tops[:b], axis=0), top)
                done[N] = top + c
        return done

    def _pool_groups(self, R: int) -> list[np.ndarray]:
        """Shared pools: consecutive groups of ``pool_batch`` missions, each with one pool
        drawn from the generator of its first mission."""
        b = self.opt.pool_batch
        return [np.arange(i, min(R, i + b)) for i in range(0, R, b)]

    @staticmethod
    def _sub_batches(R: int, per_mission: int, budget: int = 1_000_000) -> list[np.ndarray]:
        size = max(1, budget // max(per_mission, 1))
        return [np.arange(i, min(R, i + size)) for i in range(0, R, size)]

    def _slack(self, k: int, X: np.ndarray) -> np.ndarray:
        L = self.Nb - k
        e = X - self.sbar[:, k]
        pred = self.sbar[:, k + 1:] + np.einsum("tij,rj->rti", self.AK_pow[1:L + 1], e)
        return -self.c - pred @ self.C.T

    def _estimate(self, k: int, X: np.ndarray) -> np.ndarray:
        """Ŝ_k (7.22) per mission, with its 99 % interval stored."""
        M, L, slack = self.opt.estimate_samples, self.Nb - k, self._slack(k, X)
        if self.opt.pools == "fixed":
            if k not in self._fixed_est:
                self._fixed_est[k] = SortedPool(project(self._fixed_samples(k, 0, M), self.C))
            safe = M - self._fixed_est[k].failures(slack)
        elif self.opt.pools == "shared":
            safe = np.empty(len(X), dtype=np.int64)
            for idx in self._pool_groups(len(X)):
                pool = SortedPool(self._draw_Hs(self.rngs[int(idx[0])], M, L))
                safe[idx] = M - pool.failures(slack[idx])
        else:
            safe = np.empty(len(X), dtype=np.int64)
            for idx in self._sub_batches(len(X), M * L):
                Hs = self._mission_Hs(idx, np.full(idx.size, M), L).reshape(idx.size, M, L, -1)
                safe[idx] = np.all(Hs <= slack[idx, None], axis=(2, 3)).sum(axis=1)
        self.S_lo[:, k], self.S_hi[:, k] = clopper_pearson_vec(safe, M, 0.99)
        return safe / M

    def _sample_sizes(self, k: int, S_k: np.ndarray) -> np.ndarray:
        out = np.empty(S_k.shape, dtype=np.int64)
        for s in np.unique(S_k):
            key = (float(s), self.dk[k])
            if key not in self._nk_cache:
                eps = 1.0 - key[0]
                self._nk_cache[key] = self.opt.max_samples if eps <= 0 else min(
                    self.opt.max_samples,
                    sample_size(eps, self.opt.beta, key[1], self.opt.sample_bound))
            out[S_k == s] = self._nk_cache[key]
        return out

    # --- step 3: tightening and QP -----------------------------------------------------

    def _tightening(self, k: int, N_k: np.ndarray) -> np.ndarray:
        """𝓘 (R, L, rows of C_t): row-wise maxima of C_t ẽ_τ, τ = 1..L, over N_k scenarios
        plus c_t (the state rows; then the stage rows η, whose offsets are shifted by one
        in :meth:`_bounds`)."""
        L = self.Nb - k
        C, c = self.C_t, self.c_t
        T = np.empty((len(N_k), L, C.shape[0]))
        if self.opt.pools == "fixed":
            at = self._fixed_tightening(k, N_k)
            return np.stack([at[int(N)] for N in N_k])
        if self.opt.pools == "shared":
            for idx in self._pool_groups(len(N_k)):
                W = self.dist.sample(self.rngs[int(idx[0])], int(N_k[idx].max()) * L)
                E = error_samples(W.reshape(-1, L, self.n), self.emap[L])
                T[idx] = prefix_tightening(E, C, c)[N_k[idx] - 1]
            return T
        for idx in self._sub_batches(len(N_k), int(N_k.max()) * L):
            Hs = self._mission_Hs(idx, N_k[idx], L, C)
            ends = np.cumsum(N_k[idx])
            for i, a, b in zip(idx, ends - N_k[idx], ends, strict=True):
                T[i] = Hs[a:b].max(axis=0) + c
        return T

    def _bounds(self, X: np.ndarray, T: np.ndarray, qp: HorizonQP) -> np.ndarray:
        """Right-hand sides of (7.26d): ``−𝓘 − G_s s_k`` for the states at τ = 1..L, then
        ``b_y − 𝓘_y[τ] − G_ys s_k`` for the stage rows at τ = 0..L−1 (𝓘_y[0] = 0)."""
        R, L, n_c = len(X), qp.L, self.C.shape[0]
        U = -T[:, :, :n_c].reshape(R, -1) - X @ qp.G_s.T
        if self.rows is None:
            return U
        T_y = np.zeros((R, L, self.rows.b.size))
        T_y[:, 1:] = T[:, :L - 1, n_c:]
        U_y = (self.rows.b - T_y).reshape(R, -1) - X @ qp.G_ys.T
        return np.hstack([U, U_y])

    def _shifted_guess(self, L: int) -> np.ndarray | None:
        """The active set of the previous step's rows, without the rows of its first offset."""
        if self.active is None:
            return None
        n_c = self.C.shape[0]
        if self.rows is None:
            return self.active[:, n_c:]
        L_prev, r = L + 1, self.rows.b.size
        return np.hstack([self.active[:, n_c:L_prev * n_c], self.active[:, L_prev * n_c + r:]])

    _RECORDS = ("S_hat", "S_lo", "S_hi", "S_target", "N_k")
    #: the cached pools and sample sizes are functions of the design seed and (ε, d) alone
    chunk_independent = True

    def forget_stats(self) -> None:
        self._history.clear()
        for name in self._RECORDS:
            self.__dict__.pop(name, None)

    def _records(self) -> list[tuple[np.ndarray, ...]]:
        parts = [*self._history]
        if hasattr(self, "S_hat"):
            parts.append((self.S_hat, self.S_lo, self.S_hi, self.S_target, self.N_k))
        return parts

    @property
    def stats(self) -> dict:
        """Per step k, over all missions run so far: the remaining-MWPS estimate Ŝ_k of
        (7.22) (mean, 1 % quantile, mean 99 % interval), the target S_k = γ_k Ŝ_k and N_k."""
        return _summary(self._records(), self.profile)

    def chunk_stats(self) -> dict[str, np.ndarray]:
        """The per-mission records (R, N̄) and the profile seconds."""
        parts = self._records()
        if not parts:
            return {}
        out = {name: np.concatenate([p[i] for p in parts])
               for i, name in enumerate(self._RECORDS)}
        out.update({f"profile.{k}": np.array(v) for k, v in self.profile.items()})
        return out

    @classmethod
    def merge_stats(cls, parts: list[dict[str, np.ndarray]]) -> dict:
        """:attr:`stats` of the missions of all chunks (records concatenated in order)."""
        parts = [p for p in parts if p]
        if not parts:
            return {}
        records = [tuple(p[name] for name in cls._RECORDS) for p in parts]
        profile = {k.split(".", 1)[1]: float(sum(float(p[k]) for p in parts))
                   for k in parts[0] if k.startswith("profile.")}
        return _summary(records, profile)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        if not 0 <= k < self.Nb:
            raise BadInputError(f"smpc-mwps: a mission lasts {self.Nb} steps "
                                f"(controller.mission.length); step {k} asked")
        R, L, qp = len(X), self.Nb - k, self.qps[self.Nb - k]
        t0 = time.perf_counter()
        if k == 0:
            S_k = np.full(R, self.opt.S0)
        else:
            self.S_hat[:, k] = self._estimate(k, X)
            S_k = self.opt.gamma[k - 1] * self.S_hat[:, k]
        self.S_target[:, k] = S_k
        self.N_k[:, k] = N_k = self._sample_sizes(k, S_k)
        t1 = time.perf_counter()
        T = self._tightening(k, N_k)
        t2 = time.perf_counter()
        u_s = np.tile(self.u_s, L)  # ā − ū_s, s − x_s: x_s = Ax_s + Bu_s, so the
        g = 2.0 * (X - self.x_s) @ qp.F.T - 2.0 * qp.H @ u_s  # deviations obey (7.26b)
        U = self._bounds(X, T, qp)
        abar, status, self.active, fallbacks = self.batch[L].solve(g, U, self._shifted_guess(L))
        t3 = time.perf_counter()
        self.profile["estimate_s"] += t1 - t0
        self.profile["scenarios_s"] += t2 - t1
        self.profile["qp_s"] += t3 - t2
        return self._apply(k, X, abar, status, qp, fallbacks, (t3 - t0) / R)

    def _apply(self, k: int, X: np.ndarray, abar: np.ndarray, status: np.ndarray,
               qp: HorizonQP, fallbacks: int, dt: float) -> StepResult:
        R, m = len(X), self.m
        ok = status == _OPT
        U = np.empty((R, m))
        value = np.full(R, np.nan)
        a = abar[ok]
        da, x = a - np.tile(self.u_s, qp.L), X[ok] - self.x_s  # deviations from the target
        value[ok] = (np.einsum("ri,ij,rj->r", da, qp.H, da)
                     + 2 * np.einsum("ri,ij,rj->r", da, qp.F, x)
                     + np.einsum("ri,ij,rj->r", x, qp.Y, x))
        x = X[ok]
        U[ok] = a[:, :m]
        self.abar[ok, k:] = a.reshape(-1, qp.L, m)
        self.sbar[ok, k:] = (np.einsum("tij,rj->rti", qp.Phi, x)
                             + np.einsum("tij,rj->rti", qp.Gam, a))
        bad = np.flatnonzero(~ok)
        if bad.size:
            self.active[bad] = False
            if k == 0:  # no previous policy: LQR, a_t = K s_t, plan s̄_t = A_K^t s_0
                xs = X[bad]
                self.sbar[bad] = np.einsum("tij,rj->rti", self.AK_pow, xs)
                self.abar[bad] = self.sbar[bad, :-1] @ self.K.T
                U[bad] = xs @ self.K.T
            else:  # Corollary 7.2: keep π^{k−1}
                U[bad] = self.abar[bad, k] + (X[bad] - self.sbar[bad, k]) @ self.K.T
        return StepResult(U, None, status, value, np.full(R, dt), fallbacks)


register_controller("smpc-mwps")(MwpsController)


def _summary(parts: list[tuple[np.ndarray, ...]], profile: dict) -> dict:
    """Per-step summaries of the records ``(Ŝ_k, lower, upper, S_k, N_k)`` of missions."""
    if not parts:
        return {}
    S_hat, S_lo, S_hi, S_t, N_k = (np.concatenate([p[i] for p in parts]) for i in range(5))

    def per_step(a: np.ndarray, f) -> list:  # noqa: ANN001
        return [None if np.all(np.isnan(col)) else float(f(col[~np.isnan(col)]))
                for col in a.T.astype(float)]

    return {"remaining_mwps": {
        "estimate_mean": per_step(S_hat, np.mean),
        "estimate_q01": per_step(S_hat, lambda c: np.quantile(c, 0.01)),
        "interval_lower_mean": per_step(S_lo, np.mean),
        "interval_upper_mean": per_step(S_hi, np.mean),
        "target_mean": per_step(S_t, np.mean),
        "samples_N_k_median": per_step(np.where(N_k > 0, N_k, np.nan), np.median)},
        "profile_s": dict(profile)}
