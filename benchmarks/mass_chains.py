"""Template methods on lightly damped mass-spring chains (issue 26.3), one process, one thread.

The chains ``configs/examples/mass_chain_{6,8,10}.yaml`` (damping ratios 0.002-0.02, two
force inputs, a force disturbance through E) under tube-rigid, tube-mayne-langson and
smpc-ppi, beside tube-tvcs on the same chain as the yardstick of the same run (the machine
may be loaded: compare ratios, not absolute times). Prints per case the design time, the
slowest steps of ``timings_s``, the facets of each set and whether every check passed.

    python benchmarks/mass_chains.py [--sizes 6,8,10] [--reps 1]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("tube-tvcs", "tube-rigid", "tube-mayne-langson", "smpc-ppi")
TARGET_S = 10.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="6,8,10")
    ap.add_argument("--reps", type=int, default=1)
    args = ap.parse_args()
    print(f"{'case':34} {'design s':>9} {'÷ tvcs':>7}  checks  slowest steps; facets")
    with threadpool_limits(1):
        for n in (int(s) for s in args.sizes.split(",")):
            spec = ROOT / "configs" / "examples" / f"mass_chain_{n}.yaml"
            base = None
            for method in METHODS:
                problem = load_problem(spec, method=method)
                times, design = [], None
                for _ in range(args.reps):
                    t = time.perf_counter()
                    try:
                        design = design_function(method)(problem)
                    except Exception as exc:  # noqa: BLE001 - a failure is a result here
                        print(f"{spec.stem + ' ' + method:34} failed: "
                              f"{type(exc).__name__}: {exc}"[:160])
                        break
                    times.append(time.perf_counter() - t)
                if design is None or not times:
                    continue
                med = statistics.median(times)
                base = med if method == "tube-tvcs" else base
                slow = sorted(((v, k) for k, v in design.timings_s.items()), reverse=True)[:3]
                print(f"{spec.stem + ' ' + method:34} {med:9.2f} "
                      f"{med / base if base else float('nan'):7.2f}  "
                      f"{'✓ all' if design.ok else '✗':6}  "
                      + ", ".join(f"{k} {v:.1f}" for v, k in slow) + "; "
                      + ", ".join(f"{k} {S.n_facets}" for k, S in design.sets.items()))
    print(f"target: each template design succeeds, every check ✓, ≤ {TARGET_S:g} s "
          "(an idle machine)")


if __name__ == "__main__":
    main()
