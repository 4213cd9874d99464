"""Online benchmark (issue: robust tube MPC online): per-step solve time and throughput.

Prints medians and p95 of the per-step time (online problem + its KKT checks), for

* Example 3.1 and AC9 with the controller as shipped (exact critical-region cache in
  front of proxsuite: a region hit is a few matrix products, certified by its KKT test),
* the same with the cache off (every step a proxsuite solve + KKT re-check),
* the same QP written the way a typical user writes it (cvxpy, rebuilt per step),

and the end-to-end time of Example 3.1 with 1000 runs × 20 steps. Run:
``python benchmarks/online.py``. The cvxpy comparison needs ``pip install -e ".[bench]"``;
without cvxpy it is skipped with a message and everything else runs.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[1] / "configs" / "thesis"
NO_CVXPY = "cvxpy comparison skipped: cvxpy is not installed (pip install -e \".[bench]\")"


def have_cvxpy() -> bool:
    import importlib.util

    return importlib.util.find_spec("cvxpy") is not None


def per_step_times(design, x0, runs, steps, seed=0, regions=True):  # noqa: ANN001, ANN201
    ctrl = build_controller(design)
    ctrl.use_regions = regions
    res = run_closed_loop(design, x0, steps=steps, runs=runs, seed=seed, controller=ctrl)
    return res.solve_time_s.ravel(), ctrl


def cvxpy_times(design, x0, steps, seed=0):  # noqa: ANN001, ANN201
    """QP (3.24) in cvxpy, rebuilt and solved (Clarabel/OSQP default) at every step."""
    import cvxpy as cp

    p = design.problem
    n, m, N = p.n, p.m, p.N
    A, B, K, Q, R, P = p.A, p.B, design.K, p.Q, p.R, design.P
    A_K = A + B @ K
    Y = design.data["Y"]
    eta = design.data["eta"]
    r = design.sets["X_f"].A
    f, g = design.tightening["f"], design.tightening["g"]
    rng = np.random.default_rng(seed)
    x = np.array(x0, dtype=float)
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        z = cp.Variable((N + 1, n))
        v = cp.Variable((N, m))
        cons = [z[k + 1] == A @ z[k] + B @ v[k] for k in range(N)]
        s0 = x - z[0]
        cons.append(r @ s0 <= 1)
        Ak = np.eye(n)
        for k in range(N):
            cons.append(Y.C @ z[k] + Y.D @ v[k] + eta @ (Ak @ s0) <= 1 - f[k])
            Ak = A_K @ Ak
        cons.append(r @ z[N] + r @ (Ak @ s0) <= 1 - g)
        cost = sum(cp.quad_form(z[k], Q) + cp.quad_form(v[k], R) for k in range(N))
        cost = cost + cp.quad_form(z[N], P)
        prob = cp.Problem(cp.Minimize(cost), cons)
        prob.solve()
        u = v.value[0] + K @ (x - z.value[0])
        times.append(time.perf_counter() - t)
        w = rng.uniform(-0.1, 0.1, n)
        x = A @ x + B @ u + w
    return np.array(times)


def show(label: str, t: np.ndarray) -> float:
    med = statistics.median(t)
    print(f"  {label:<52} median {1e6 * med:9.1f} µs   p95 {1e6 * np.percentile(t, 95):9.1f} µs")
    return med


def main() -> None:
    ex1 = load_problem(ROOT / "ch3_ex1_double_integrator.yaml")
    ac9 = load_problem(ROOT / "ch3_ex2_ac9.yaml")
    d1 = design_function("tube-tvcs")(ex1)
    d9 = design_function("tube-tvcs")(ac9)
    print("Example 3.1 (tube-tvcs, N = 10), 1000 runs × 20 steps:")
    t, ctrl = per_step_times(d1, ex1.x0, 1000, 20)
    shipped = show("shipped (region cache + proxsuite), per step", t)
    print(f"    region cache: {ctrl.stats['region_cache']}, proxsuite solves "
          f"{ctrl.stats['solves']}, fallbacks {ctrl.stats['fallbacks']}")
    t, _ = per_step_times(d1, ex1.x0, 1, 20)
    show("shipped, a single run of 20 steps (no batch)", t)
    t, _ = per_step_times(d1, ex1.x0, 100, 20, regions=False)
    prox = show("proxsuite + KKT check every step (cache off)", t)
    if have_cvxpy():
        tc = cvxpy_times(d1, ex1.x0, 40)
        typical = show("cvxpy, QP rebuilt per step (typical user code)", tc)
        print(f"  ratio cvxpy / shipped: {typical / shipped:,.0f}×;  cvxpy / proxsuite: "
              f"{typical / prox:,.0f}×")
    else:
        print(f"  {NO_CVXPY}")
    ends = []
    for _ in range(5):
        t0 = time.perf_counter()
        d = design_function("tube-tvcs")(ex1)
        run_closed_loop(d, ex1.x0, steps=20, runs=1000, seed=0)
        ends.append(time.perf_counter() - t0)
    print(f"  end to end (design + 1000 runs × 20 steps): median {statistics.median(ends):.3f} s")

    print("AC9 (tube-tvcs, n = 10, m = 4, N = 20):")
    t, ctrl = per_step_times(d9, ac9.x0, 1, 20)
    show("shipped, one run of 20 steps", t)
    t, ctrl = per_step_times(d9, ac9.x0, 100, 20)
    show("shipped, 100 runs × 20 steps", t)
    print(f"    region cache: {ctrl.stats['region_cache']}")
    t, _ = per_step_times(d9, ac9.x0, 5, 20, regions=False)
    show("proxsuite + KKT check every step (cache off)", t)
    if have_cvxpy():
        show("cvxpy, QP rebuilt per step", cvxpy_times(d9, ac9.x0, 10))
    else:
        print(f"  {NO_CVXPY}")


if __name__ == "__main__":
    with threadpool_limits(limits=1):
        main()
