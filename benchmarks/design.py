"""Benchmark of the chapter-3 offline designs (prints medians, one process, one thread).

Cases: Example 3.1 full design under each tube method (tube-tvcs, tube-chisci, tube-rigid,
tube-mayne-langson), AC9 tube-tvcs (K, P, X_f, tightenings), and the ε-outer mRPI of
Example 3.1 at ε = 10⁻⁶ (``mrpi_outer`` + ``to_hpolytope``). Each case runs once to warm
up, then ``--reps`` times (default 20); the per-step medians come from ``design.timings_s``.

    python benchmarks/design.py                 # medians and targets
    python benchmarks/design.py --profile ac9   # + cProfile of one case (top 25, cumulative)
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from umpc_cli.core.sets.invariant import mrpi_outer
from umpc_cli.core.synthesis.registry import Design, design_function
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[1]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
AC9 = ROOT / "configs" / "thesis" / "ch3_ex2_ac9.yaml"
TUBE_METHODS = ("tube-tvcs", "tube-chisci", "tube-rigid", "tube-mayne-langson")
TARGET_MS = {"ex31": 5.0, "ac9": 20.0, "mrpi": 10.0}


def measure(fn: Callable[[], object], reps: int) -> tuple[list[float], list[object]]:
    """Wall times (s) of ``reps`` calls after one warm-up call, and their results."""
    fn()
    times, results = [], []
    for _ in range(reps):
        t = time.perf_counter()
        results.append(fn())
        times.append(time.perf_counter() - t)
    return times, results


def step_medians(designs: list[Design]) -> dict[str, float]:
    keys = list(designs[0].timings_s)
    return {k: statistics.median(d.timings_s.get(k, 0.0) for d in designs) for k in keys}


def report(label: str, times: list[float], target_ms: float | None,
           steps: dict[str, float] | None = None) -> None:
    med = 1e3 * statistics.median(times)
    tail = ""
    if target_ms is not None:
        tail = f"   target ≤ {target_ms:g} ms: {'met' if med <= target_ms else 'MISSED'}"
    print(f"{label:<34} median {med:8.2f} ms   min {1e3 * min(times):8.2f} ms{tail}")
    for k, v in (steps or {}).items():
        print(f"    {k:<30} {1e3 * v:8.3f} ms")


def cases() -> dict[str, Callable[[], object]]:
    p31 = load_problem(EX31)
    pac9 = load_problem(AC9)
    out: dict[str, Callable[[], object]] = {}
    for m in TUBE_METHODS:
        prob = p31.with_method(m)
        fn = design_function(m)
        out[f"ex31:{m}"] = lambda prob=prob, fn=fn: fn(prob)
    out["ac9"] = lambda: design_function("tube-tvcs")(pac9)
    K = design_function("tube-tvcs")(p31).K
    A_K = p31.A + p31.B @ K

    def mrpi() -> object:
        res = mrpi_outer(A_K, p31.W, 1e-6)
        return res, res.to_hpolytope()

    out["mrpi"] = mrpi
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--profile", choices=["ex31", "ac9", "mrpi"], default=None)
    args = ap.parse_args()
    with threadpool_limits(limits=1):
        run = cases()
        print(f"chapter-3 offline design, {args.reps} repetitions after one warm-up "
              f"(numpy {np.__version__}, 1 thread)")
        for name, fn in run.items():
            times, results = measure(fn, args.reps)
            if name == "mrpi":
                res, S = results[0]
                report(f"mRPI ε=1e-6 (s={res.s}, {S.n_facets} facets)", times, TARGET_MS["mrpi"])
                continue
            designs = [r for r in results if isinstance(r, Design)]
            label = name if name != "ac9" else "ac9:tube-tvcs"
            extra = designs[0].info.get("X_f_facets")
            if extra is not None:
                label += f" ({extra} X_f facets)"
            report(label, times, TARGET_MS[name.split(":")[0]], step_medians(designs))
        if args.profile:
            key = next(k for k in run if k.startswith(args.profile))
            prof = cProfile.Profile()
            prof.enable()
            for _ in range(args.reps):
                run[key]()
            prof.disable()
            print(f"\ncProfile of {key} × {args.reps} (cumulative):")
            pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
