"""Export benchmark (issues #13, #25): critical-region enumeration time, the law's
verification (time and result), export sizes, and the C evaluator's time per step on the
states a closed-loop Monte Carlo meets.

Parameters beyond 2-D (issue #25): condensed MPC QPs of tests/solvers/mpqp_cases.py
(n_θ = 3, 4, 6; 1–3 inputs; degenerate ones with duplicated and nearly parallel rows) are
enumerated and verified, and with ``--vehicle`` the 4-state, 2-input
configs/examples/vehicle_lateral.yaml is exported (long: minutes).

For Example 3.1 and DC-DC: the explicit law is enumerated (``umpc export --format c``),
the C pair is compiled with ``cc -O2`` and a timing driver that replays ``simulate``'s
states (1000 runs × 20 / 25 steps) through ``umpc_step`` (the previous region tried first,
as in a real loop) and through ``umpc_eval`` without a hint (sequential point location, the
worst case). Prints medians over repetitions.
Issue #24 (``--table``): per case the law (explicit / implicit), the regions or the QP
size, the export time, code + data bytes of the compiled controller (``size`` of the
objects, DAQP's included), the C step's median and worst time over every step of a
closed-loop replay of ``simulate`` (a timing main, ``clock_gettime`` around each
``umpc_step``, best of 3 passes per step), DAQP's iteration certificate (or its empirical
maximum), and the replay error max |u_C − u_simulate|.
Issue #24 (``--ppopt``): umpc's enumeration and ppopt's (Python multiparametric solver;
``pip install ppopt``, the ``[bench]`` extra) on the same parametric QPs, regions and
time (wall and CPU).
Run: ``python benchmarks/export.py [--table] [--ppopt] [--vehicle] [--skip-2d]``.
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
            umpc_init(&st);
            for (int k = 0; k < hdr[1]; ++k) {
                umpc_step(&st, x + ((long)r * hdr[1] + k) * UMPC_NX, NULL, u);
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


STEP_DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "umpc_controller.h"
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
                          return t.tv_sec + 1e-9 * t.tv_nsec; }
/* stdin: int32 runs, steps; runs*steps*UMPC_NX doubles. stdout: the inputs, then per step
 * the best of 3 closed-loop passes' time (s), then the statuses (int32). */
int main(void) {
    int hdr[2];
    if (fread(hdr, sizeof(int), 2, stdin) != 2) return 2;
    long n = (long)hdr[0] * hdr[1];
    double *x = malloc(sizeof(double) * n * UMPC_NX), *u = malloc(sizeof(double) * n * UMPC_NU);
    double *t = malloc(sizeof(double) * n);
    int *st = malloc(sizeof(int) * n);
    umpc_state *s = malloc(sizeof(umpc_state));
    if (fread(x, sizeof(double), n * UMPC_NX, stdin) != (size_t)(n * UMPC_NX)) return 2;
    for (long i = 0; i < n; ++i) t[i] = 1e9;
    for (int pass = 0; pass < 3; ++pass)
        for (int r = 0; r < hdr[0]; ++r) {
            umpc_init(s);
            for (int k = 0; k < hdr[1]; ++k) {
                long i = (long)r * hdr[1] + k;
                double t0 = now();
                st[i] = umpc_step(s, x + i * UMPC_NX, NULL, u + i * UMPC_NU);
                double dt = now() - t0;
                if (dt < t[i]) t[i] = dt;
            }
        }
    fwrite(u, sizeof(double), n * UMPC_NU, stdout);
    fwrite(t, sizeof(double), n, stdout);
    fwrite(st, sizeof(int), n, stdout);
    return 0;
}
"""


def table_row(spec: Path, law: str, runs: int = 1000, steps: int = 40,
              certify_seconds: float = 60.0) -> str:
    """One row of the issue #24 table (module docstring)."""
    import json

    cc = shutil.which("cc") or "cc"
    design = umpc.design(spec)
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        design.export(tmp, format="c", law=law, certify_seconds=certify_seconds)
        export_s = time.perf_counter() - t
        doc = json.loads((Path(tmp) / "controller.json").read_text(encoding="utf-8"))
        srcs = sorted(p.name for p in Path(tmp).glob("*.c"))
        objs = []
        for src in srcs:
            obj = Path(tmp) / (src[:-2] + ".o")
            subprocess.run([cc, "-std=c99", "-O2", "-c", src, "-o", str(obj)], check=True,
                           cwd=tmp)
            objs.append(str(obj))
        sz = subprocess.run(["size", "-t", *objs], capture_output=True, text=True,
                            check=True).stdout.splitlines()[-1].split()
        text, data, bss = (int(v) for v in sz[:3])
        (Path(tmp) / "steps.c").write_text(STEP_DRIVER, encoding="utf-8")
        exe = Path(tmp) / "steps"
        subprocess.run([cc, "-std=c99", "-O2", "-o", str(exe), "steps.c", *srcs, "-lm"],
                       check=True, cwd=tmp)
        sim = umpc.simulate(design, runs=runs, steps=steps, seed=0)
        X = np.ascontiguousarray(sim.x[:, :-1], dtype=np.float64)
        data_in = np.array([runs, steps], dtype=np.int32).tobytes() + X.tobytes()
        out = subprocess.run([str(exe)], input=data_in, capture_output=True, check=True).stdout
    n, m = runs * steps, sim.u.shape[2]
    u = np.frombuffer(out[: 8 * n * m]).reshape(runs, steps, m)
    dt = np.frombuffer(out[8 * n * m: 8 * n * (m + 1)])
    status = np.frombuffer(out[8 * n * (m + 1):], dtype=np.int32)
    err = float(np.abs(u - sim.u).max())
    if doc["evaluator"] == "explicit":
        size_txt = f"{doc['explicit']['count']} regions"
        its = "—"
    else:
        q = doc["implicit"]["qp_size"]
        size_txt = f"{q['variables']} var × {q['inequalities']} ineq"
        c = doc["implicit"]["certificate"]
        its = (f"{c['worst_case_iterations']} ({c['method']})" if c["worst_case_iterations"]
               is not None else f"not certified; sampled max {c['empirical_max_iterations']}")
    bad = int(np.sum(status < 0))
    return (f"| {spec.stem} | {doc['evaluator']} | {size_txt} | {export_s:.1f} | "
            f"{text + data} (+{bss} bss) | {1e9 * np.median(dt):.0f} ns | "
            f"{1e9 * dt.max():.0f} ns | {its} | {err:.1e} | {bad} |")


def bench_table() -> None:
    """The issue #24 table."""
    print("| case | law | regions / QP | export s | code+data bytes | C step median | "
          "C step worst | DAQP iterations | replay error | fallback steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ex = ROOT.parent / "examples"
    for spec, law in [(ROOT / "ch3_ex1_double_integrator.yaml", "explicit"),
                      (ROOT / "ch3_ex1_double_integrator.yaml", "implicit"),
                      (ROOT / "ch4_dcdc.yaml", "explicit"), (ROOT / "ch4_dcdc.yaml", "implicit"),
                      (ROOT / "ch3_ex2_ac9.yaml", "implicit"),
                      (ex / "vehicle_lateral.yaml", "implicit")]:
        print(table_row(spec, law), flush=True)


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
        ver = ex["verification"]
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
    print(f"  verification: {'passed' if ver['ok'] else 'FAILED'} in {ver['seconds']:.2f} s "
          f"({ver['lps']} LPs, {ver['samples']} samples, uncovered volume ≤ "
          f"{ver['uncovered_fraction_bound']:.2g} at {100 * ver['confidence']:g} %)")
    hint, scan = (1e9 * statistics.median(rows[:, i]) for i in (0, 1))
    print(f"  C step, closed loop (previous region first): median {hint:.0f} ns; no hint "
          f"(sequential search): median {scan:.0f} ns ({X.shape[0]}×{X.shape[1]} states, "
          f"{reps} repetitions)")


def bench_nd() -> None:
    """Enumeration and verification of parametric QPs beyond 2-D (issue #25)."""
    import importlib.util

    from umpc_cli.core.solvers.mpqp import enumerate_regions
    from umpc_cli.core.verification.explicit_law import verify_law

    path = ROOT.parents[1] / "tests" / "solvers" / "mpqp_cases.py"
    spec = importlib.util.spec_from_file_location("mpqp_cases", path)
    cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cases)
    print("| n_θ | inputs | N | degenerate | regions | enumeration s | verification s | "
          "result |")
    print("|---|---|---|---|---|---|---|---|")
    for n, m, N, deg in [(3, 1, 3, False), (3, 3, 2, True), (4, 2, 3, False),
                         (4, 2, 3, True), (6, 1, 2, False)]:
        H, F, G, h, G_p, _, _ = cases.mpc_qp(n, m, N, seed=10 * n + m, degenerate=deg)
        en = enumerate_regions(H, F, G, h, G_p, max_seconds=900, max_regions=50_000)
        ver = verify_law(H, F, G, h, G_p, en.regions, samples=4000)
        res = "complete, verified" if en.complete and ver.ok else (
            f"{'complete' if en.complete else f'{en.unresolved_facets} unresolved'}, "
            f"{'verified' if ver.ok else 'FAILED ' + ver.failed.name}")
        print(f"| {n} | {m} | {N} | {deg} | {len(en.regions)} | {en.seconds:.1f} | "
              f"{ver.seconds:.1f} | {res} |", flush=True)


PPOPT_RUN = r"""
import sys, time, numpy as np
from ppopt.mpqp_program import MPQP_Program
from ppopt.mp_solvers.solve_mpqp import solve_mpqp, mpqp_algorithm
z = np.load(sys.argv[1])
H, F, G, h, G_p, lo, hi = (z[k] for k in ("H", "F", "G", "h", "G_p", "lo", "hi"))
n = lo.size
A_t = np.vstack([np.eye(n), -np.eye(n)])
b_t = np.r_[hi, -lo][:, None]
t, c = time.perf_counter(), time.process_time()
# ppopt's form: min 1/2 x'Qx + theta'H'x + c'x  s.t.  A x <= b + F theta,  A_t theta <= b_t
prog = MPQP_Program(G, h[:, None], np.zeros((H.shape[0], 1)), F, H, A_t, b_t, -G_p)
sol = solve_mpqp(prog, mpqp_algorithm[sys.argv[2]])
print(len(sol.critical_regions), time.perf_counter() - t, time.process_time() - c)
"""


def vehicle_qp(N: int) -> tuple[np.ndarray, ...]:
    """The parametric QP ``(H, F, G, h, G_p)`` of the vehicle (tube-tvcs) at horizon N."""
    import yaml

    from umpc_cli.core.controllers.export import export_qp

    spec = yaml.safe_load((ROOT.parent / "examples" / "vehicle_lateral.yaml").read_text(
        encoding="utf-8"))
    spec["horizon"] = N
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "vehicle.yaml"
        path.write_text(yaml.safe_dump(spec), encoding="utf-8")
        qp = export_qp(umpc.design(path).core)
    cols = qp.qp_columns()
    return qp.H, qp.F[:, cols], qp.G, qp.g, -qp.E[:, cols]


def bench_ppopt(timeout: float = 600.0) -> None:
    """umpc's enumeration and ppopt's (combinatorial, graph) on the same parametric QPs:
    regions, wall and CPU seconds (the machine is shared: CPU time is the fair measure).
    ppopt (``pip install ppopt``, an optional benchmark dependency) solves over the
    feasible set's bounding box (its parameter space must be given); umpc over the
    feasible set itself. ppopt runs in a subprocess stopped at ``timeout``."""
    import importlib.util
    import os
    import sys

    from umpc_cli.core.sets.sampling import parameter_box
    from umpc_cli.core.solvers.mpqp import enumerate_regions

    path = ROOT.parents[1] / "tests" / "solvers" / "mpqp_cases.py"
    spec = importlib.util.spec_from_file_location("mpqp_cases", path)
    cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cases)
    qps = [(f"random n_θ={n}, m={m}, N={N}{', degenerate' if d else ''}",
            cases.mpc_qp(n, m, N, seed=10 * n + m, degenerate=d)[:5])
           for n, m, N, d in [(3, 1, 3, False), (3, 3, 2, True), (4, 2, 3, False),
                              (4, 2, 3, True), (6, 1, 2, False)]]
    qps += [(f"vehicle tube-tvcs N={N}", vehicle_qp(N)) for N in (5, 20)]
    print("| QP | umpc regions | umpc s (CPU s) | ppopt combinatorial | ppopt graph |")
    print("|---|---|---|---|---|")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    for name, (H, F, G, h, G_p) in qps:
        c0 = time.process_time()
        en = enumerate_regions(H, F, G, h, G_p, max_seconds=timeout, max_regions=100_000)
        cpu = time.process_time() - c0
        ours = f"{en.seconds:.1f} ({cpu:.1f})" + ("" if en.complete else " incomplete")
        lo, hi = parameter_box(G, h, G_p)
        cells = []
        with tempfile.TemporaryDirectory() as tmp:
            data = Path(tmp) / "qp.npz"
            np.savez(data, H=H, F=F, G=G, h=h, G_p=G_p, lo=lo, hi=hi)
            for algo in ("combinatorial", "graph"):
                try:
                    out = subprocess.run([sys.executable, "-c", PPOPT_RUN, str(data), algo],
                                         capture_output=True, text=True, timeout=timeout,
                                         env=env, check=True).stdout.split()
                    cells.append(f"{out[-3]} regions, {float(out[-2]):.1f} s "
                                 f"({float(out[-1]):.1f})")
                except subprocess.TimeoutExpired:
                    cells.append(f"stopped at {timeout:g} s")
                except subprocess.CalledProcessError as e:
                    cells.append("failed: " + (e.stderr.strip().splitlines() or ["?"])[-1][:60])
        print(f"| {name} | {len(en.regions)} | {ours} | {cells[0]} | {cells[1]} |", flush=True)


def bench_vehicle(max_seconds: float = 3600.0) -> None:
    """The 4-state, 2-input vehicle of issue #25, exported with a large budget."""
    import json

    design = umpc.design(ROOT.parent / "examples" / "vehicle_lateral.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        design.export(tmp, format="json", max_regions=200_000, max_seconds=max_seconds)
        total = time.perf_counter() - t
        doc = json.loads((Path(tmp) / "controller.json").read_text(encoding="utf-8"))
    ex = doc["explicit"]
    if not ex:
        print(f"vehicle_lateral: no law ({doc['explicit_omitted']}); {total:.0f} s")
        return
    ver = ex["verification"]
    print(f"vehicle_lateral: {ex['count']} regions, enumerated in "
          f"{ex['enumeration']['seconds']:.0f} s, verification "
          f"{'passed' if ver['ok'] else 'FAILED'} in {ver['seconds']:.0f} s")
    for c in ver["checks"]:
        print(f"  {c['name']}: {c['detail']}")


if __name__ == "__main__":
    import sys

    if "--table" in sys.argv:
        bench_table()
        sys.exit(0)
    if "--ppopt" in sys.argv:
        bench_ppopt()
        sys.exit(0)
    if "--skip-2d" not in sys.argv:
        bench("ch3_ex1_double_integrator.yaml")
        bench("ch4_dcdc.yaml")
    bench_nd()
    if "--vehicle" in sys.argv:
        bench_vehicle()
