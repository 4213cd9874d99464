"""mwcc-dp with its design margin on the 1-D toy of thesis §6.5 at 2001 cells (issue 26,
item 6): medians of ``design.timings_s`` over ``--reps`` designs in one process.

The ch6_toy spec (configs/thesis/ch6_toy.yaml) with ``controller.grid.states: 2001``; the
margin step (``design_margin``) is the optimum at ε, its loss on the ×3 finer grid, and the
claimed policy at ε′. Target: the whole design ≤ 5 s. The CPU time (``time.process_time``)
is printed too: on a machine shared by many it is what an idle machine's wall time would
be (one thread).

    python benchmarks/mwcc_margin.py            # 3 designs
    python benchmarks/mwcc_margin.py --reps 1 --states 1101
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace
from pathlib import Path

from threadpoolctl import threadpool_limits

from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

TOY = Path(__file__).resolve().parents[1] / "configs" / "thesis" / "ch6_toy.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--states", type=int, default=2001)
    args = ap.parse_args()
    p = load_problem(TOY)
    grid = dict(p.options["grid"], states=args.states)
    p = replace(p, options={**p.options, "grid": grid})
    design = design_function("mwcc-dp")
    totals, cpus, steps = [], [], []
    with threadpool_limits(limits=1):
        for _ in range(args.reps):
            t, c = time.perf_counter(), time.process_time()
            d = design(p)
            totals.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
            steps.append(d.timings_s)
    dp = d.info["dp"]
    print(f"mwcc-dp ch6_toy, {args.states} cells, {args.reps} designs, medians (1 BLAS thread)")
    wall, cpu = statistics.median(totals), statistics.median(cpus)
    print(f"  design                        {wall:8.2f} s (CPU {cpu:.2f} s)   target ≤ 5 s: "
          f"wall {'met' if wall <= 5 else 'MISSED'}, CPU {'met' if cpu <= 5 else 'MISSED'}")
    for k in steps[0]:
        print(f"    {k:<28} {statistics.median(s[k] for s in steps):8.2f} s")
    print(f"  ε′ = {dp['design_risk']:.6g}, margin {dp['margin']}")
    print(f"  claimed policy: cost {dp['policies']['lp']['cost']:.10g}, "
          f"MWPS {dp['policies']['lp']['mwps']:.10g}, refined {dp['refined']}")


if __name__ == "__main__":
    main()
