"""A design reused across commands (issue 26.5), whole processes, the same run.

``umpc design SPEC -o DIR``, then ``umpc simulate SPEC -o DIR`` (reuses the kept design)
and ``umpc simulate SPEC -o DIR --redesign`` alternately, ``--reps`` times each. Prints the
medians of the process wall time, of simulation.json's in-run ``timings_s.simulation``
and their difference (the overhead over the simulation itself: start-up, loading and
checking the design, writing the artifacts). Target: the reused run's overhead ≤ 1 s for
the 10-state chain. On a loaded machine compare within the run, not against the target.

    python benchmarks/reuse.py [--spec configs/examples/mass_chain_10.yaml] [--runs 20]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _umpc(*args: str) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "umpc_cli", *args, "--quiet"], check=True)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "configs/examples/mass_chain_10.yaml"))
    ap.add_argument("--runs", default="20")
    ap.add_argument("--steps", default="20")
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        t_design = _umpc("design", args.spec, "-o", str(out))
        sim = ["simulate", args.spec, "-o", str(out), "--runs", args.runs,
               "--steps", args.steps]
        rows: dict[str, list[tuple[float, float]]] = {"reused": [], "--redesign": []}
        for _ in range(args.reps):
            for name, extra in (("reused", []), ("--redesign", ["--redesign"])):
                wall = _umpc(*sim, *extra)
                doc = json.loads((out / "simulation.json").read_text())
                rows[name].append((wall, doc["timings_s"]["simulation"]))
    print(f"{Path(args.spec).name}: design {t_design:.2f} s (process); simulate "
          f"{args.runs} runs × {args.steps} steps, medians of {args.reps}:")
    for name, r in rows.items():
        wall = statistics.median(w for w, _ in r)
        simt = statistics.median(s for _, s in r)
        print(f"  {name:11} process {wall:6.2f} s, simulation {simt:6.2f} s, "
              f"overhead {wall - simt:6.2f} s")
    print("target: reused overhead ≤ 1 s")


if __name__ == "__main__":
    main()
