"""``umpc simulate`` of DC-DC (ch4_dcdc, smpc-ppi), 10⁴ runs × 25 steps, as whole processes
(issue 26: ≤ 2.0 s), with the floor ``python -c "import numpy, scipy.optimize"`` measured in
the same run (alternating, medians).

Each repetition simulates into a fresh folder (no design reused); ``--reused`` simulates
into the same folder again (the design kept by the first run is reused).

    python benchmarks/dcdc_simulate.py               # 5 repetitions
    python benchmarks/dcdc_simulate.py --tree ../other-checkout   # another checkout's code
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"


def wall(cmd: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one process: on a machine shared by
    many, the CPU time is what an idle machine's wall time would be (one thread)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)  # cwd: `-m` puts it before PYTHONPATH
    t = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return t, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--tree", type=Path, default=ROOT, help="checkout whose code runs")
    ap.add_argument("--reused", action="store_true")
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=str(args.tree))
    floor_cmd = [sys.executable, "-c", "import numpy, scipy.optimize"]
    tmp = Path(tempfile.mkdtemp(prefix="umpc-dcdc-"))
    sim, floor = [], []
    try:
        for i in range(args.reps):
            out = tmp / ("same" if args.reused else f"run{i}")
            cmd = [sys.executable, "-m", "umpc_cli", "simulate", str(DCDC), "-o", str(out),
                   "--runs", "10000", "--steps", "25", "--quiet"]
            if args.reused and i == 0:
                wall(cmd, env, args.tree)  # designs and keeps the design
            floor.append(wall(floor_cmd, env, args.tree))
            sim.append(wall(cmd, env, args.tree))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"DC-DC simulate 10⁴ × 25 ({args.tree}), {args.reps} alternating repetitions, "
          "medians: wall (CPU = user + system)")
    for label, xs in (("umpc simulate process", sim), ("floor (numpy, scipy.opt.)", floor)):
        w, c = statistics.median(t for t, _ in xs), statistics.median(c for _, c in xs)
        tail = f"   target ≤ 2.0 s: {'met' if w <= 2.0 else 'MISSED'}" if xs is sim else ""
        print(f"  {label:<26} {w:6.2f} s ({c:5.2f} s){tail}")


if __name__ == "__main__":
    main()
