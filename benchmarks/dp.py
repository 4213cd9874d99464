"""Benchmark of the mwcc-dp grid machinery (thesis ch. 6): medians over repeats.

Cases (N = 10, MWPS ≥ 0.9, binding): 1-D ``s⁺ = s + a + w`` with 2001 states × 41 inputs
(target ≤ 5 s) and the 2-D double integrator of ``configs/thesis/ch6_2d.yaml`` with
101 × 101 states × 21 inputs (target ≤ 120 s); rows truncated at 6σ. Timed: kernel build,
unconstrained DP + its evaluation, the Lagrangian λ search (every pass is one DP (6.8)),
evaluation of the feasible policy; memory of the sparse kernel (nnz, MB). The exact
occupation LP is timed separately on small grids (it is the bottleneck: HiGHS simplex).

Run: ``python benchmarks/dp.py [--repeats 3] [--quick]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from umpc_cli.core.distributions import Gaussian
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.methods.mwcc_dp import build_model, design_mwcc_dp
from umpc_cli.core.synthesis.mwcc_dp.evaluate import GridPolicy, evaluate_policy, unconstrained_dp
from umpc_cli.core.synthesis.mwcc_dp.lagrangian import LagrangianModel, solve_lagrangian


def box(lo: list[float], hi: list[float]) -> HPolytope:
    n = len(lo)
    return HPolytope(np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -np.array(lo)]))


def one_d(states: int, inputs: int, sigma: float = 0.02) -> Problem:
    return Problem("bench-1d", np.eye(1), np.eye(1), box([-1], [1]), box([-0.1], [0.1]), None,
                   None, Gaussian(np.zeros(1), sigma**2 * np.eye(1)), np.eye(1), np.eye(1),
                   P=np.eye(1), x_ref=np.array([0.97]), N=10, method="mwcc-dp",
                   options={"mission": {"length": 10, "risk": 0.1},
                            "grid": {"states": states, "inputs": inputs, "refine": 0}},
                   x0=np.array([0.5]))


def two_d(states: int, inputs: int, sigma: float = 0.02) -> Problem:
    return Problem("bench-2d", np.array([[1, 0.2], [0, 1.0]]), np.array([[0.02], [0.2]]),
                   box([-1, -1], [1, 1]), box([-1], [1]), None, None,
                   Gaussian(np.zeros(2), sigma**2 * np.eye(2)), np.diag([1, 0.1]),
                   np.array([[0.1]]), P=np.diag([1, 0.1]), x_ref=np.array([0.97, 0]), N=10,
                   method="mwcc-dp", options={"mission": {"length": 10, "risk": 0.1},
                                              "grid": {"states": states, "inputs": inputs,
                                                       "refine": 0}},
                   x0=np.array([0.3, 0]))


def run_dp(p: Problem) -> dict[str, float]:
    t: dict[str, float] = {}
    s = time.perf_counter()
    m = build_model(p)
    t["kernel"] = time.perf_counter() - s
    s = time.perf_counter()
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    unc = GridPolicy.deterministic(act, a0, act, m.kernel.n_u)
    v = evaluate_policy(m.kernel, m.grid.safe, m.cost, unc)
    t["unconstrained"] = time.perf_counter() - s
    s = time.perf_counter()
    lm = LagrangianModel(m.kernel, m.grid.safe, m.cost, m.N, act, v.C_failed)
    lag = solve_lagrangian(lm, 0.9)
    t["lagrangian"] = time.perf_counter() - s
    s = time.perf_counter()
    ev = evaluate_policy(m.kernel, m.grid.safe, m.cost, lag.up.policy)
    t["evaluation"] = time.perf_counter() - s
    t["total"] = sum(t.values())
    t.update(nnz=m.kernel.nnz, MB=m.kernel.megabytes, passes=lag.passes,
             mwps_unc=v.mwps, mwps_lag=ev.mwps, cost=lag.mixture_cost)
    return t


def report(name: str, runs: list[dict[str, float]], target: float) -> None:
    med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    print(f"{name}: total {med['total']:.2f} s (target ≤ {target:g} s) | kernel "
          f"{med['kernel']:.2f} s, unconstrained {med['unconstrained']:.2f} s, lagrangian "
          f"{med['lagrangian']:.2f} s ({int(med['passes'])} DP passes), evaluation "
          f"{med['evaluation']:.2f} s | nnz {int(med['nnz']):,}, {med['MB']:.0f} MB | MWPS "
          f"unconstrained {med['mwps_unc']:.4f}, Lagrangian {med['mwps_lag']:.4f}, optimum "
          f"{med['cost']:.6f}  [median of {len(runs)}]")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="smaller grids (smoke run)")
    a = ap.parse_args()
    s1, u1, s2, u2 = (401, 21, 41, 11) if a.quick else (2001, 41, 101, 21)
    report(f"1-D {s1} states x {u1} inputs x N=10",
           [run_dp(one_d(s1, u1)) for _ in range(a.repeats)], 5)
    report(f"2-D {s2}x{s2} states x {u2} inputs x N=10",
           [run_dp(two_d(s2, u2)) for _ in range(max(1, a.repeats - 2))], 120)
    for name, p in (("1-D 151 x 21, σ = 0.1", one_d(151, 21, 0.1)),
                    ("2-D 21x21 x 5, σ = 0.05", two_d(21, 5, 0.05))):
        p = Problem(**{**p.__dict__, "options": {**p.options, "grid": {
            **p.options["grid"], "lp": "always"}}})
        s = time.perf_counter()
        d = design_mwcc_dp(p)
        lp = d.info["dp"]["lp_size"]
        print(f"LP {name}: {lp['variables']} variables, {lp['nnz']:,} nnz: LP "
              f"{d.timings_s['lp']:.2f} s, design {time.perf_counter() - s:.2f} s")


if __name__ == "__main__":
    main()
