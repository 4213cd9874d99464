"""Benchmark of the QP adapters on tube-MPC-like QP sequences (prints medians).

Cases (sizes printed): a double-integrator tube MPC with N = 10 in sparse form
(32 variables, 20 equalities, 80 inequalities) and condensed (12 variables, 80
inequalities), and an AC9-size random system (n = 10, m = 4, N = 20: 290 variables,
200 equalities, 600 inequalities). The vectors come from a closed-loop simulation with
bounded disturbances and a slowly moving reference, so consecutive QPs differ a little.

    python benchmarks/qp_adapter.py            # timings, all cases
    python benchmarks/qp_adapter.py --modes    # warm-start reliability per proxsuite mode
    python benchmarks/qp_adapter.py --batch    # BatchQP/solve_in_parallel vs a loop
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from umpc_cli.core.solvers.kkt import KKTChecker
from umpc_cli.core.solvers.proxsuite_qp import ProxSettings, ProxsuiteQP
from umpc_cli.core.solvers.qp import DenseQP, SparseQP
from umpc_cli.core.synthesis.lqr import dlqr


@dataclass
class Case:
    """A QP family ``(H, A, C)`` plus a sequence of vectors ``(g, b, l, u)``."""

    name: str
    H: np.ndarray
    A: np.ndarray
    C: np.ndarray
    seq: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def _polygon(nx: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """k unit normals: ±e_i first, then random directions."""
    F = np.vstack([np.eye(nx), -np.eye(nx)])
    if k > 2 * nx:
        R = rng.standard_normal((k - 2 * nx, nx))
        F = np.vstack([F, R / np.linalg.norm(R, axis=1, keepdims=True)])
    return F[:k]


def tube_mpc(A: np.ndarray, B: np.ndarray, N: int, n_term: int, n_tube: int, xmax: float,
             umax: float, wmax: float, rng: np.random.Generator, runs: int,
             steps: int) -> tuple[Case, Case]:
    """Sparse and condensed tube-MPC QPs and a closed-loop vector sequence for both."""
    nx, nu = B.shape
    Q, R = np.eye(nx), 0.1 * np.eye(nu)
    lq = dlqr(A, B, Q, R)
    K, P = lq.K, lq.P
    nz, nv = nx * (N + 1), nu * N
    n = nz + nv
    H = 2 * sla.block_diag(*([Q] * N), P, *([R] * N))
    Aeq = np.zeros((N * nx, n))
    for k in range(N):
        Aeq[k * nx:(k + 1) * nx, (k + 1) * nx:(k + 2) * nx] = np.eye(nx)
        Aeq[k * nx:(k + 1) * nx, k * nx:(k + 1) * nx] = -A
        Aeq[k * nx:(k + 1) * nx, nz + k * nu:nz + (k + 1) * nu] = -B
    Fx, Fu = _polygon(nx, 2 * nx, rng), _polygon(nu, 2 * nu, rng)
    Ft, Fz = _polygon(nx, n_term, rng), _polygon(nx, n_tube, rng)
    rows, ub = [], []
    for k in range(N):
        Mz = np.zeros((2 * nx, n))
        Mz[:, k * nx:(k + 1) * nx] = Fx
        rows.append(Mz)
        ub.append(np.full(2 * nx, 0.9 * xmax))
    for k in range(N):
        Mv = np.zeros((2 * nu, n))
        Mv[:, nz + k * nu:nz + (k + 1) * nu] = Fu
        rows.append(Mv)
        ub.append(np.full(2 * nu, 0.8 * umax))
    Mt = np.zeros((n_term, n))
    Mt[:, N * nx:nz] = Ft
    rows.append(Mt)
    ub.append(np.full(n_term, 0.2 * xmax))
    M0 = np.zeros((n_tube, n))
    M0[:, :nx] = -Fz  # x − z0 ∈ Z = {Fz e ≤ h_Z}  ⇔  −Fz z0 ≤ h_Z − Fz x
    rows.append(M0)
    C = np.vstack(rows)
    u_fixed = np.concatenate(ub)
    hZ = 2 * wmax * np.ones(n_tube)
    T = np.zeros((n, nx + nv))  # condensing: w = T [z0; v]
    for k in range(N + 1):
        Ak = np.linalg.matrix_power(A, k)
        T[k * nx:(k + 1) * nx, :nx] = Ak
        for j in range(k):
            T[k * nx:(k + 1) * nx, nx + j * nu:nx + (j + 1) * nu] = (
                np.linalg.matrix_power(A, k - 1 - j) @ B)
    T[nz:, nx:] = np.eye(nv)
    Hc, Cc = T.T @ H @ T, C @ T
    ref = DenseQP(H, Aeq, C, warm_start=False)
    seq_s, seq_c = [], []
    l = np.full(C.shape[0], -np.inf)
    for _ in range(runs):
        x = rng.uniform(-0.5, 0.5, nx) * xmax
        r = np.zeros(nx)
        for _ in range(steps):
            r = np.clip(r + rng.uniform(-0.02, 0.02, nx) * xmax, -0.1 * xmax, 0.1 * xmax)
            g = -2 * np.concatenate([np.tile(Q @ r, N), P @ r, np.zeros(nv)])
            u = np.concatenate([u_fixed, hZ - Fz @ x])
            b = np.zeros(N * nx)
            seq_s.append((g, b, l, u))
            seq_c.append((T.T @ g, np.zeros(0), l, u))
            res = ref.solve(g, b, l, u)
            if not res.ok:
                x = rng.uniform(-0.3, 0.3, nx) * xmax
                continue
            z0, v0 = res.x[:nx], res.x[nz:nz + nu]
            uk = np.clip(v0 + K @ (x - z0), -umax, umax)
            x = A @ x + B @ uk + rng.uniform(-wmax, wmax, nx)
    sz = f"{n} var / {Aeq.shape[0]} eq / {C.shape[0]} in"
    szc = f"{Hc.shape[0]} var / 0 eq / {Cc.shape[0]} in"
    return (Case(f"sparse tube MPC ({sz})", H, Aeq, C, seq_s),
            Case(f"condensed tube MPC ({szc})", Hc, np.zeros((0, Hc.shape[0])), Cc, seq_c))


def double_integrator(rng: np.random.Generator, runs: int, steps: int) -> tuple[Case, Case]:
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    return tube_mpc(A, B, 10, 12, 8, 5.0, 1.0, 0.05, rng, runs, steps)


def ac9_size(rng: np.random.Generator, runs: int, steps: int) -> Case:
    nx, nu = 10, 4
    A = rng.standard_normal((nx, nx))
    A *= 0.98 / max(abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((nx, nu))
    return tube_mpc(A, B, 20, 20, 20, 5.0, 2.0, 0.02, rng, runs, steps)[0]


def _median_us(f, seq) -> tuple[float, float]:
    t = []
    for v in seq:
        t0 = time.perf_counter_ns()
        f(*v)
        t.append(time.perf_counter_ns() - t0)
    return float(np.median(t)) / 1e3, float(np.percentile(t, 99)) / 1e3


def timings(case: Case, sparse: bool = False) -> None:
    print(f"\n== {case.name}: {len(case.seq)} solves")
    chk = KKTChecker(case.H, case.A, case.C)
    for warm in (True, False):
        cls = SparseQP if sparse else DenseQP
        for c in ([DenseQP, SparseQP] if sparse else [cls]):
            qp = c(case.H, case.A, case.C, warm_start=warm)
            med, p99 = _median_us(qp.solve, case.seq)
            print(f"  {c.__name__:8s} warm={warm!s:5s}  median {med:8.1f} µs  p99 {p99:8.1f} µs"
                  f"  stats {qp.stats}")
    qp = DenseQP(case.H, case.A, case.C, warm_start=False)
    r = [qp.solve(*v) for v in case.seq]
    ok = [(v, x) for v, x in zip(case.seq, r, strict=True) if x.ok]
    med, _ = _median_us(lambda v, x: chk.residuals(*v, x.x, x.y, x.z), ok)
    print(f"  KKT check alone: median {med:.1f} µs")


def modes(case: Case, settings: ProxSettings) -> None:
    """Reliability of each proxsuite initial guess on the raw (unchecked) answers."""
    print(f"\n== warm-start modes on {case.name}: {len(case.seq)} QPs")
    chk = KKTChecker(case.H, case.A, case.C)
    ref = DenseQP(case.H, case.A, case.C, warm_start=False)
    xref = [ref.solve(*v) for v in case.seq]
    print(f"  reference (checked chain) stats: {ref.stats}")
    for mode in ("warm", "cold", "none"):
        p = ProxsuiteQP(case.H, case.A, case.C, mode=mode, settings=settings)
        bad_status = bad_kkt = bad_x = 0
        iters, ts = [], []
        for v, rr in zip(case.seq, xref, strict=True):
            t0 = time.perf_counter_ns()
            a = p.solve(*v)
            ts.append(time.perf_counter_ns() - t0)
            iters.append(a.iterations)
            if not rr.ok:
                continue
            if a.x is None:
                bad_status += 1
                continue
            if max(chk.residuals(*v, a.x, a.y, a.z)) > 1e-6:
                bad_kkt += 1
            if np.max(np.abs(a.x - rr.x)) > 1e-5 * (1 + np.max(np.abs(rr.x))):
                bad_x += 1
        nok = sum(r.ok for r in xref)
        print(f"  {mode:5s}: of {nok} feasible QPs, status≠SOLVED {bad_status}, KKT rejected "
              f"{bad_kkt}, x off by >1e-5 {bad_x}; median iters {np.median(iters):.0f}, "
              f"median {np.median(ts) / 1e3:.1f} µs (raw, no check)")


def batch(case: Case, settings: ProxSettings, R: int = 200) -> None:
    """R independent QPs with the same matrices: loop of objects vs proxsuite BatchQP."""
    import proxsuite

    d = proxsuite.proxqp.dense
    vecs = case.seq[:R]
    n, ne, ni = case.H.shape[0], case.A.shape[0], case.C.shape[0]
    objs = [ProxsuiteQP(case.H, case.A, case.C, mode="cold", settings=settings) for _ in vecs]
    t0 = time.perf_counter()
    for o, v in zip(objs, vecs, strict=True):
        o.solve(*v)
    t_loop = time.perf_counter() - t0
    bqp = d.BatchQP()
    for g, b, l, u in vecs:
        q = bqp.init_qp_in_place(n, ne, ni)
        q.settings.eps_abs, q.settings.eps_rel = settings.eps_abs, 0.0
        q.settings.initial_guess = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        q.init(case.H, g, case.A if ne else None, b if ne else None, case.C, l, u)
    times = {}
    for th in (1, 2):
        t0 = time.perf_counter()
        d.solve_in_parallel(bqp, num_threads=th)
        times[th] = time.perf_counter() - t0
    print(f"\n== batch of {R} on {case.name}: loop {1e6 * t_loop / R:.1f} µs/QP, "
          f"solve_in_parallel 1 thread {1e6 * times[1] / R:.1f} µs/QP, "
          f"2 threads {1e6 * times[2] / R:.1f} µs/QP (re-solve of the same batch; no check)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", action="store_true")
    ap.add_argument("--batch", action="store_true")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--max-iter", type=int, default=1000)
    ap.add_argument("--eps", type=float, default=1e-9)
    ap.add_argument("--eps-inf", type=float, default=1e-6, help="eps_primal_inf (--modes)")
    ap.add_argument("--gap", action="store_true", help="check_duality_gap=True")
    ap.add_argument("--no-ac9", action="store_true")
    a = ap.parse_args()
    s = ProxSettings(eps_abs=a.eps, max_iter=a.max_iter, check_duality_gap=a.gap,
                     eps_primal_inf=a.eps_inf)
    rng = np.random.default_rng(0)
    sparse_di, cond_di = double_integrator(rng, a.runs, a.steps)
    cases = [sparse_di, cond_di]
    ac9 = None if a.no_ac9 else ac9_size(rng, max(2, a.runs // 4), a.steps)
    if a.modes:
        for c in cases + ([ac9] if ac9 else []):
            modes(c, s)
        return
    if a.batch:
        for c in cases + ([ac9] if ac9 else []):
            batch(c, s)
        return
    for c in cases:
        timings(c)
    if ac9 is not None:
        timings(ac9, sparse=True)


if __name__ == "__main__":
    main()
