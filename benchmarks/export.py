"""Export benchmark (issue #13): critical-region enumeration time, export sizes, and the
C evaluator's time per step on the states a closed-loop Monte Carlo meets.

For Example 3.1 and DC-DC: the explicit law is enumerated (``umpc export --format c``),
the C pair is compiled with ``cc -O2`` and a timing driver that replays ``simulate``'s
states (1000 runs × 20 / 25 steps) through ``umpc_step`` (the previous region tried first,
as in a real loop) and through ``umpc_eval`` without a hint (sequential point location, the
worst case). Prints medians over repetitions. Run: ``python benchmarks/export.py``.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import umpc

ROOT = Path(__file__).resolve().parents[1] / "configs" / "thesis"

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "umpc_controller.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
                          return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(void) {
    int hdr[3];
    if (fread(hdr, sizeof(int), 3, stdin) != 3) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x = malloc(sizeof(double) * n * UMPC_NX), u[UMPC_NU], sink = 0.0;
    double *P = malloc(sizeof(double) * n * UMPC_NP);
    if (fread(x, sizeof(double), n * UMPC_NX, stdin) != (size_t)(n * UMPC_NX)) return 2;
    if (fread(P, sizeof(double), n * UMPC_NP, stdin) != (size_t)(n * UMPC_NP)) return 2;
    for (int rep = 0; rep < hdr[2]; ++rep) {
        double t0 = now();
        for (int r = 0; r < hdr[0]; ++r) {
            umpc_state st;
            umpc_reset(&st, x + (long)r * hdr[1] * UMPC_NX);
            for (int k = 0; k < hdr[1]; ++k) {
                umpc_step(&st, x + ((long)r * hdr[1] + k) * UMPC_NX, u);
                sink += u[0];
            }
        }
        double t1 = now();
        for (long i = 0; i < n; ++i) {  /* no hint: sequential point location */
            umpc_eval(P + i * UMPC_NP, u, -1);
            sink += u[0];
        }
        double t2 = now();
        printf("%.6e %.6e\n", (t1 - t0) / n, (t2 - t1) / n);
    }
    fprintf(stderr, "%g\n", sink);
    return 0;
}
"""


def bench(spec: str, reps: int = 7) -> None:
    design = umpc.design(ROOT / spec)
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        paths = design.export(tmp, format="c")
        export_s = time.perf_counter() - t
        sizes = {p.name: p.stat().st_size for p in paths}
        import json

        doc = json.loads((Path(tmp) / "controller.json").read_text(encoding="utf-8"))
        ex = doc["explicit"]
        sim = umpc.simulate(design, runs=1000, seed=0)
        X = np.ascontiguousarray(sim.x[:, :-1], dtype=np.float64)
        P = X if doc["n_p"] == X.shape[2] else np.concatenate([X, sim.z], axis=2)
        exe = Path(tmp) / "bench"
        (Path(tmp) / "bench.c").write_text(DRIVER, encoding="utf-8")
        subprocess.run([shutil.which("cc") or "cc", "-std=c99", "-O2", "-o", str(exe),
                        "bench.c", "umpc_controller.c", "-lm"], check=True, cwd=tmp)
        data = (np.array([X.shape[0], X.shape[1], reps], dtype=np.int32).tobytes() + X.tobytes()
                + np.ascontiguousarray(P, dtype=np.float64).tobytes())
        out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
        rows = np.array([[float(v) for v in line.split()] for line in out.decode().splitlines()])
        obj = (Path(tmp) / "umpc_controller.o")
        subprocess.run([shutil.which("cc") or "cc", "-std=c99", "-O2", "-c", "umpc_controller.c",
                        "-o", str(obj)], check=True, cwd=tmp)
        size_o = obj.stat().st_size
    kb = {k: f"{v / 1e3:.0f} kB" for k, v in sizes.items()}
    print(f"{spec}: {ex['count']} regions, enumerated in {ex['enumeration']['seconds']:.2f} s "
          f"(export total {export_s:.2f} s); controller.json {kb['controller.json']}, "
          f"umpc_controller.c {kb['umpc_controller.c']}, object {size_o / 1e3:.0f} kB")
    hint, scan = (1e9 * statistics.median(rows[:, i]) for i in (0, 1))
    print(f"  C step, closed loop (previous region first): median {hint:.0f} ns; no hint "
          f"(sequential search): median {scan:.0f} ns ({X.shape[0]}×{X.shape[1]} states, "
          f"{reps} repetitions)")


if __name__ == "__main__":
    bench("ch3_ex1_double_integrator.yaml")
    bench("ch4_dcdc.yaml")
