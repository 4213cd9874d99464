"""Benchmark of umpc's start-up: the wall time of whole ``umpc`` processes (prints medians).

A CI pipeline calls umpc many times, so the time to start matters. Targets (issue #15):
``umpc --version`` and ``umpc --help`` ≤ 0.3 s, ``umpc validate`` of a thesis config ≤ 0.8 s;
(issue #26) ``umpc design`` of Ex. 3.1 ≤ the floor ``python -c "import numpy,
scipy.optimize"`` + 0.4 s, measured in the same run (DC-DC's design is reported beside it).
Each case runs once to warm the file cache, then ``--reps`` times (default 15) as a fresh
subprocess of the installed ``umpc`` script.

    python benchmarks/startup.py
    python benchmarks/startup.py --importtime   # + the 15 slowest imports of each case
    PYTHONPATH=/path/to/other/checkout python benchmarks/startup.py --module
                                                # `python -m umpc_cli` (honours PYTHONPATH):
                                                # compare two versions on the same machine;
                                                # run it from outside any checkout (python -m
                                                # puts the working directory first on sys.path)
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"
OUT = Path(tempfile.mkdtemp(prefix="umpc-startup-"))
FLOOR = "floor"  # a target relative to `python -c "import numpy, scipy.optimize"`
CASES: list[tuple[str, list[str], float | tuple[str, float]]] = [
    ("umpc --version", ["--version"], 0.3),
    ("umpc --help", ["--help"], 0.3),
    ("umpc validate ch3_ex1", ["validate", str(EX31)], 0.8),
    ("umpc schema", ["schema"], 0.8),
    ("umpc design ch3_ex1", ["design", str(EX31), "-o", str(OUT / "ex31"), "--quiet"],
     (FLOOR, 0.4)),
    ("umpc design ch4_dcdc", ["design", str(DCDC), "-o", str(OUT / "dcdc"), "--quiet"],
     (FLOOR, 0.4)),
]


def umpc_command(module: bool = False) -> list[str]:
    exe = None if module else shutil.which("umpc")
    return [exe] if exe else [sys.executable, "-m", "umpc_cli"]


def wall_time(argv: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t


def slowest_imports(args: list[str], top: int = 15) -> list[tuple[float, str]]:
    """``python -X importtime``: the cumulative import times (s) of the slowest modules."""
    res = subprocess.run([sys.executable, "-X", "importtime", "-m", "umpc_cli", *args],
                         capture_output=True, text=True, check=False)
    rows = []
    for line in res.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            _, cum, name = line.split("|")
            if cum.strip().isdigit():
                rows.append((int(cum) * 1e-6, name.rstrip()))
    return sorted(rows, reverse=True)[:top]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--importtime", action="store_true")
    ap.add_argument("--module", action="store_true", help="run python -m umpc_cli")
    a = ap.parse_args()
    base = umpc_command(a.module)
    env_note = f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    print(f"start-up of {' '.join(base)} ({a.reps} runs each, medians; {env_note})")
    floor_argv = [sys.executable, "-c", "import numpy, scipy.optimize"]
    wall_time(floor_argv)
    floor = statistics.median(wall_time(floor_argv) for _ in range(a.reps))
    print(f"  {'floor: numpy+scipy.optimize':26s} median {floor:6.3f} s")
    for label, args, rule in CASES:
        target = rule if isinstance(rule, float) else floor + rule[1]
        wall_time(base + args)
        ts = [wall_time(base + args) for _ in range(a.reps)]
        med = statistics.median(ts)
        flag = "ok" if med <= target else "OVER"
        print(f"  {label:26s} median {med:6.3f} s  min {min(ts):6.3f} s  "
              f"target ≤ {target:.2f} s  {flag}")
        if a.importtime:
            for t, name in slowest_imports(args):
                print(f"      {t:6.3f} s  {name}")


if __name__ == "__main__":
    main()
