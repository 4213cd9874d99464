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
 * stdout: runs*steps*UMPC_NU doubles (inputs), then runs*steps int32 (statuses: the
 * region of an explicit law), then runs*steps int32 (DAQP's iterations; 0: explicit). */
int main(void) {
    int hdr[2];
    if (fread(hdr, sizeof(int), 2, stdin) != 2) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x = malloc(sizeof(double) * n * UMPC_NX), *u = malloc(sizeof(double) * n * UMPC_NU);
    int *reg = malloc(sizeof(int) * n), *its = malloc(sizeof(int) * n);
    umpc_state *st = malloc(sizeof(umpc_state));
    if (fread(x, sizeof(double), n * UMPC_NX, stdin) != (size_t)(n * UMPC_NX)) return 2;
    for (int r = 0; r < hdr[0]; ++r) {
        umpc_init(st);
        for (int k = 0; k < hdr[1]; ++k) {
            long i = (long)r * hdr[1] + k;
            reg[i] = umpc_step(st, x + i * UMPC_NX, NULL, u + i * UMPC_NU);
#if UMPC_MAX_ITERATIONS > 0
            its[i] = st->iterations;
#else
            its[i] = 0;
#endif
        }
    }
    fwrite(u, sizeof(double), n * UMPC_NU, stdout);
    fwrite(reg, sizeof(int), n, stdout);
    fwrite(its, sizeof(int), n, stdout);
    return 0;
}
"""
OF_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "umpc_controller.h"
/* Output feedback. stdin: int32 runs, steps; runs*UMPC_NX doubles (x0 of each run); then
 * runs*steps*UMPC_NY doubles (the measurements y_k), and with a setpoint (UMPC_NR > 0)
 * runs*steps*UMPC_NR doubles (r_k). stdout: runs*steps*UMPC_NU doubles (inputs),
 * runs*steps int32 (statuses), runs*steps int32 (DAQP's iterations; 0: explicit),
 * runs*steps*UMPC_NX doubles (the estimate x^_k each step's law used). */
int main(void) {
    int hdr[2];
    if (fread(hdr, sizeof(int), 2, stdin) != 2) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x0 = malloc(sizeof(double) * hdr[0] * UMPC_NX);
    double *y = malloc(sizeof(double) * n * UMPC_NY), *u = malloc(sizeof(double) * n * UMPC_NU);
    double *xh = malloc(sizeof(double) * n * UMPC_NX);
    double *r = malloc(sizeof(double) * (n * UMPC_NR + 1));
    int *reg = malloc(sizeof(int) * n), *its = malloc(sizeof(int) * n);
    umpc_state *st = malloc(sizeof(umpc_state));
    if (fread(x0, sizeof(double), hdr[0] * UMPC_NX, stdin) != (size_t)(hdr[0] * UMPC_NX))
        return 2;
    if (fread(y, sizeof(double), n * UMPC_NY, stdin) != (size_t)(n * UMPC_NY)) return 2;
    if (UMPC_NR > 0 && fread(r, sizeof(double), n * UMPC_NR, stdin) != (size_t)(n * UMPC_NR))
        return 2;
    for (int q = 0; q < hdr[0]; ++q) {
        umpc_init(st);
        if (umpc_step(st, y, UMPC_NR > 0 ? r : NULL, u) != UMPC_NO_ESTIMATE) return 3;
        umpc_set_estimate(st, x0 + q * UMPC_NX);
        for (int k = 0; k < hdr[1]; ++k) {
            long i = (long)q * hdr[1] + k;
            for (int j = 0; j < UMPC_NX; ++j) xh[i * UMPC_NX + j] = st->xhat[j];
            reg[i] = umpc_step(st, y + i * UMPC_NY, UMPC_NR > 0 ? r + i * UMPC_NR : NULL,
                               u + i * UMPC_NU);
#if UMPC_MAX_ITERATIONS > 0
            its[i] = st->iterations;
#else
            its[i] = 0;
#endif
        }
    }
    fwrite(u, sizeof(double), n * UMPC_NU, stdout);
    fwrite(reg, sizeof(int), n, stdout);
    fwrite(its, sizeof(int), n, stdout);
    fwrite(xh, sizeof(double), n * UMPC_NX, stdout);
    return 0;
}
"""
TRACKING_DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "umpc_controller.h"
/* Tracking. stdin: int32 runs, steps; runs*steps*UMPC_NX doubles (the states met), then
 * runs*steps*UMPC_NR doubles (the setpoint in force). stdout: runs*steps*UMPC_NU doubles
 * (inputs), runs*steps int32 (statuses), runs*steps int32 (DAQP's iterations), then
 * runs*steps*UMPC_NT doubles (the target theta_r each step used). */
int main(void) {
    int hdr[2];
    if (fread(hdr, sizeof(int), 2, stdin) != 2) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x = malloc(sizeof(double) * n * UMPC_NX), *u = malloc(sizeof(double) * n * UMPC_NU);
    double *r = malloc(sizeof(double) * n * UMPC_NR), *th = malloc(sizeof(double) * n * UMPC_NT);
    int *reg = malloc(sizeof(int) * n), *its = malloc(sizeof(int) * n);
    umpc_state *st = malloc(sizeof(umpc_state));
    if (fread(x, sizeof(double), n * UMPC_NX, stdin) != (size_t)(n * UMPC_NX)) return 2;
    if (fread(r, sizeof(double), n * UMPC_NR, stdin) != (size_t)(n * UMPC_NR)) return 2;
    for (int q = 0; q < hdr[0]; ++q) {
        umpc_init(st);
        if (umpc_step(st, x, NULL, u) != UMPC_BAD_SETPOINT) return 3;
        for (int k = 0; k < hdr[1]; ++k) {
            long i = (long)q * hdr[1] + k;
            reg[i] = umpc_step(st, x + i * UMPC_NX, r + i * UMPC_NR, u + i * UMPC_NU);
            its[i] = st->iterations;
            for (int j = 0; j < UMPC_NT; ++j) th[i * UMPC_NT + j] = st->theta_r[j];
        }
    }
    fwrite(u, sizeof(double), n * UMPC_NU, stdout);
    fwrite(reg, sizeof(int), n, stdout);
    fwrite(its, sizeof(int), n, stdout);
    fwrite(th, sizeof(double), n * UMPC_NT, stdout);
    return 0;
}
"""
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror"]


def compile_driver(folder: Path, extra: tuple[str, ...] = (), driver: str = DRIVER) -> Path:
    """Compile the exported C (the controller, and DAQP's files of an implicit law) with
    the replay driver (strict C99, warnings as errors)."""
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler (cc) on this machine")
    (folder / "driver.c").write_text(driver, encoding="utf-8")
    exe = folder / ("replay" + "".join(extra).replace("-", "_"))
    sources = [str(folder / "driver.c")] + sorted(
        str(p) for p in folder.glob("*.c") if p.name != "driver.c")
    subprocess.run([cc, *CFLAGS, *extra, "-o", str(exe), *sources, "-lm"], check=True,
                   cwd=folder)
    return exe


def replay(exe: Path, X: np.ndarray, nu: int, iterations: bool = False
           ) -> tuple[np.ndarray, ...]:
    """Inputs (runs, steps, nu) and statuses (runs, steps; an explicit law's regions) of
    the C controller at the states X (runs, steps, nx), one closed loop per run (and DAQP's
    iteration counts, with ``iterations``)."""
    runs, steps, _ = X.shape
    data = np.array([runs, steps], dtype=np.int32).tobytes() + np.ascontiguousarray(
        X, dtype=np.float64).tobytes()
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    n = runs * steps
    u = np.frombuffer(out[: 8 * n * nu], dtype=np.float64).reshape(runs, steps, nu)
    rest = np.frombuffer(out[8 * n * nu:], dtype=np.int32).reshape(2, runs, steps)
    return (u, rest[0], rest[1]) if iterations else (u, rest[0])


def replay_measured(exe: Path, X0: np.ndarray, Y: np.ndarray, nu: int,
                    R: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """Inputs (runs, steps, nu), statuses, DAQP's iterations and the estimates x̂_k
    (runs, steps, nx) of an output-feedback C controller (:data:`OF_DRIVER`) started at
    ``x̂₀ = X0`` (runs, nx) and given the measurements Y (runs, steps, ny) (and, for a
    tracking design, the setpoints R (runs, steps, nr))."""
    runs, steps, _ = Y.shape
    nx = X0.shape[1]
    data = (np.array([runs, steps], dtype=np.int32).tobytes()
            + np.ascontiguousarray(X0, dtype=np.float64).tobytes()
            + np.ascontiguousarray(Y, dtype=np.float64).tobytes()
            + (b"" if R is None else np.ascontiguousarray(R, dtype=np.float64).tobytes()))
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    n = runs * steps
    u = np.frombuffer(out[: 8 * n * nu], dtype=np.float64).reshape(runs, steps, nu)
    ints = np.frombuffer(out[8 * n * nu: 8 * n * nu + 8 * n], dtype=np.int32).reshape(
        2, runs, steps)
    xh = np.frombuffer(out[8 * n * nu + 8 * n:], dtype=np.float64).reshape(runs, steps, nx)
    return u, ints[0], ints[1], xh


def replay_tracking(exe: Path, X: np.ndarray, R: np.ndarray, nu: int, nt: int
                    ) -> tuple[np.ndarray, ...]:
    """Inputs (runs, steps, nu), statuses, DAQP's iterations and the targets θ_r (runs,
    steps, nt) of a tracking C controller (:data:`TRACKING_DRIVER`) at the states X and
    setpoints R (runs, steps, nr), one closed loop per run."""
    runs, steps, _ = X.shape
    data = (np.array([runs, steps], dtype=np.int32).tobytes()
            + np.ascontiguousarray(X, dtype=np.float64).tobytes()
            + np.ascontiguousarray(R, dtype=np.float64).tobytes())
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    n = runs * steps
    u = np.frombuffer(out[: 8 * n * nu], dtype=np.float64).reshape(runs, steps, nu)
    ints = np.frombuffer(out[8 * n * nu: 8 * n * nu + 8 * n], dtype=np.int32).reshape(
        2, runs, steps)
    th = np.frombuffer(out[8 * n * nu + 8 * n:], dtype=np.float64).reshape(runs, steps, nt)
    return u, ints[0], ints[1], th
