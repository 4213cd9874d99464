"""Helpers of the export tests: the C replay driver, compiled with the system's cc."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "umpc_controller.h"
/* stdin: int32 runs, steps; then runs*steps*UMPC_NX doubles (the states met).
 * stdout: runs*steps*UMPC_NU doubles (inputs), then runs*steps int32 (regions). */
int main(void) {
    int hdr[2];
    if (fread(hdr, sizeof(int), 2, stdin) != 2) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x = malloc(sizeof(double) * n * UMPC_NX), *u = malloc(sizeof(double) * n * UMPC_NU);
    int *reg = malloc(sizeof(int) * n);
    if (fread(x, sizeof(double), n * UMPC_NX, stdin) != (size_t)(n * UMPC_NX)) return 2;
    for (int r = 0; r < hdr[0]; ++r) {
        umpc_state st;
        umpc_reset(&st, x + (long)r * hdr[1] * UMPC_NX);
        for (int k = 0; k < hdr[1]; ++k) {
            long i = (long)r * hdr[1] + k;
            reg[i] = umpc_step(&st, x + i * UMPC_NX, u + i * UMPC_NU);
        }
    }
    fwrite(u, sizeof(double), n * UMPC_NU, stdout);
    fwrite(reg, sizeof(int), n, stdout);
    return 0;
}
"""


def compile_driver(folder: Path) -> Path:
    """Compile the exported C pair with the replay driver (strict C99, warnings as errors)."""
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler (cc) on this machine")
    (folder / "driver.c").write_text(DRIVER, encoding="utf-8")
    exe = folder / "replay"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror",
                    "-o", str(exe), str(folder / "driver.c"),
                    str(folder / "umpc_controller.c"), "-lm"], check=True, cwd=folder)
    return exe


def replay(exe: Path, X: np.ndarray, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (runs, steps, nu) and regions (runs, steps) of the C law at the states X
    (runs, steps, nx), one closed loop per run."""
    runs, steps, _ = X.shape
    data = np.array([runs, steps], dtype=np.int32).tobytes() + np.ascontiguousarray(
        X, dtype=np.float64).tobytes()
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    n = runs * steps
    u = np.frombuffer(out[: 8 * n * nu], dtype=np.float64).reshape(runs, steps, nu)
    reg = np.frombuffer(out[8 * n * nu:], dtype=np.int32).reshape(runs, steps)
    return u, reg
