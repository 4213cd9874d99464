"""smpc-mwps online on the 10-state mass chain (issue 26, item 4): per mission-step solve
time, medians, wall and CPU, with where the time goes.

configs/examples/mass_chain_10.yaml with ``method: smpc-mwps``, a mission of 40 steps
(``controller.mission.length``; the spec's own horizon is 10) and 200 runs, as the issue
measured (``fixed`` pools, the default). The solve time of a mission-step is the step's
batch time (estimate of S_k, scenarios and tightening, QP (7.26) with its checks) over the
missions of the batch, as simulation.json's ``solver.solve_time_s``; the CPU time is
measured the same way (``time.process_time``), which is what an idle machine's wall time
would be on a machine shared by many. Target: median ≤ 1 ms.

    python benchmarks/mwps_online.py                 # 200 runs × 40 steps
    python benchmarks/mwps_online.py --runs 1000
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from threadpoolctl import threadpool_limits

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

CHAIN = Path(__file__).resolve().parents[1] / "configs" / "examples" / "mass_chain_10.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--length", type=int, default=40)
    args = ap.parse_args()
    doc = yaml.safe_load(CHAIN.read_text())
    doc["controller"] = {"method": "smpc-mwps", "mission": {"length": args.length}}
    doc["simulation"].update(steps=args.length, runs=args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "mass_chain_10_mwps.yaml"
        spec.write_text(yaml.safe_dump(doc))
        p = load_problem(spec)
    with threadpool_limits(limits=1):
        t = time.perf_counter()
        d = design_function("smpc-mwps")(p)
        t_design = time.perf_counter() - t
        ctrl = build_controller(d)
        cpu: list[float] = []
        real_step = ctrl.step

        def step(k: int, X: np.ndarray):  # noqa: ANN202 - StepResult
            c = time.process_time()
            out = real_step(k, X)
            cpu.append((time.process_time() - c) / len(X))
            return out

        ctrl.step = step  # type: ignore[method-assign]
        t = time.perf_counter()
        r = run_closed_loop(d, p.x0, steps=args.length, runs=args.runs, seed=0, controller=ctrl)
        t_sim = time.perf_counter() - t
    wall = float(np.median(r.solve_time_s))
    med_cpu = statistics.median(np.repeat(cpu, args.runs))
    print(f"smpc-mwps, 10-state chain, {args.runs} runs × {args.length} steps (1 BLAS thread)")
    print(f"  design {t_design:.1f} s, simulation {t_sim:.1f} s")
    print(f"  solve per mission-step, median: wall {1e3 * wall:.2f} ms, CPU {1e3 * med_cpu:.2f} ms"
          f"   target ≤ 1 ms: wall {'met' if wall <= 1e-3 else 'MISSED'}, "
          f"CPU {'met' if med_cpu <= 1e-3 else 'MISSED'}")
    prof = ctrl.profile
    total = sum(prof.values())
    print("  where (wall): " + ", ".join(f"{k} {v:.2f} s ({100 * v / total:.0f} %)"
                                         for k, v in prof.items()))
    print(f"  statuses: {dict(zip(*np.unique(r.status, return_counts=True), strict=True))}, "
          f"fallbacks {r.fallbacks}")


if __name__ == "__main__":
    main()
