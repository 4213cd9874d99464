"""Timings of the stochastic methods (thesis ch. 4 and 5), medians of repeated runs.

    python benchmarks/stochastic.py            # DC-DC smpc-ppi design + 10⁴ × 25 Monte Carlo
    python benchmarks/stochastic.py --prs      # also smpc-prs: design + 10³ × 25 Monte Carlo

Targets (smpc-ppi): design ≤ 50 ms; 10⁴ runs × 25 steps end to end ≤ 1 s.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "thesis"


def median_time(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Median wall time of ``fn()`` over ``repeat`` calls (after one warm-up call)."""
    out = fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def bench(config: str, method: str, runs: int, steps: int, repeat: int) -> None:
    p = load_problem(CONFIGS / config)
    design = design_function(method)
    t_design, d = median_time(lambda: design(p), repeat)
    t_mc, r = median_time(lambda: run_closed_loop(d, p.x0, steps=steps, runs=runs, seed=0),
                          max(1, repeat // 3))
    viol = ~p.X.contains(r.x[:, 1:])
    solve = np.median(r.solve_time_s)
    print(f"{method:9s} {config}")
    print(f"  design                      median {t_design * 1e3:8.1f} ms")
    for name, t in d.timings_s.items():
        print(f"    {name:34s} {t * 1e3:8.2f} ms (last run)")
    print(f"  Monte Carlo {runs} × {steps}    median {t_mc:8.3f} s "
          f"(per-QP median {solve * 1e6:.0f} µs)")
    print(f"  max per-step state violation rate {viol.mean(axis=0).max():.4f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prs", action="store_true", help="also benchmark smpc-prs")
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    bench("ch4_dcdc.yaml", "smpc-ppi", 10_000, 25, args.repeat)
    if args.prs:
        bench("ch5_prs.yaml", "smpc-prs", 1_000, 25, 3)


if __name__ == "__main__":
    main()
