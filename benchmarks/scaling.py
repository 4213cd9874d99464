"""Scaling benchmark (issue #10): design time, facet counts, QP rows and the median online
step of every method, for systems of growing state dimension.

Cases
-----
* ``rand-n<n>-m<m>``: seeded random stabilizable systems, n = 2, 3, 4, 6, 8, 10 and
  m = 1–3 — ``A`` with spectral radius 1.02 (mildly unstable), ``B`` Gaussian (controllable
  almost surely), ``X = [−1, 1]ⁿ``, ``U = [−2, 2]ᵐ``, ``W`` a box with half-widths 1–5 % of
  X's; Q = I, R = I, N = 10; smpc-ppi gets a Gaussian w with the box's half-widths as
  standard deviations / 3;
* ``ac9``: thesis Example 3.2 (``configs/thesis/ch3_ex2_ac9.yaml``);
* ``cart3``: the 3-state cart of ``configs/examples/cart3.yaml`` (and its Gaussian
  variant ``cart3_gaussian.yaml`` for smpc-ppi).

For each case and method: the design time (median of ``--reps`` designs after a warm-up),
the facet count of each set, the QP's inequality rows, and the median online step of a short
closed loop (``--runs`` × ``--steps`` from the largest feasible ``s·x̄``, x̄ the spec's x₀ or
``(1, −1, 1, …)``; see :func:`start`). Timings are wall clock
on whatever machine runs this; on a shared machine take the medians with care.

    python benchmarks/scaling.py                      # all cases, all methods
    python benchmarks/scaling.py --cases cart3 --methods tube-rigid --reps 3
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
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import UmpcError
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[1]
TUBES = ("tube-tvcs", "tube-chisci", "tube-rigid", "tube-mayne-langson")
METHODS = (*TUBES, "smpc-ppi")
SIZES = ((2, 1), (3, 1), (4, 2), (6, 2), (8, 3), (10, 3))


def random_spec(n: int, m: int, seed: int) -> dict:
    """A seeded random stabilizable system with box constraints and a small box W."""
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    A = 1.02 * M / max(abs(np.linalg.eigvals(M)))
    B = rng.standard_normal((n, m))
    half = rng.uniform(0.01, 0.05, n)
    return {
        "version": 1, "name": f"rand-n{n}-m{m}",
        "system": {"A": A.tolist(), "B": B.tolist()},
        "constraints": {"state": {"box": {"lower": [-1.0] * n, "upper": [1.0] * n}},
                        "input": {"box": {"lower": [-2.0] * m, "upper": [2.0] * m}}},
        "disturbance": {"set": {"box": {"lower": (-half).tolist(), "upper": half.tolist()}},
                        "distribution": {"type": "uniform"}},
        "cost": {"Q": {"eye": n, "scale": 1}, "R": {"eye": m, "scale": 1}, "P": "lqr"},
        "feedback": {"K": "lqr"}, "horizon": 10,
        "controller": {"method": "tube-tvcs"},
        "simulation": {"steps": 30, "runs": 20, "seed": 0},
    }


def gaussian_variant(spec: dict) -> dict:
    """The same system with w ~ N(0, diag((half/3)²)) and risks 0.2 (for smpc-ppi)."""
    out = dict(spec)
    half = np.asarray(spec["disturbance"]["set"]["box"]["upper"])
    out["disturbance"] = {"distribution": {"type": "gaussian", "mean": [0.0] * half.size,
                                           "cov": np.diag((half / 3) ** 2).tolist()}}
    out["controller"] = {"method": "smpc-ppi",
                         "chance": {"state_risk": 0.2, "input_risk": 0.2}}  # thesis §4.5
    return out


def cases(folder: Path) -> dict[str, dict[str, Path]]:
    """Case name → {"robust": spec path, "gaussian": spec path}."""
    out = {}
    for n, m in SIZES:
        spec = random_spec(n, m, seed=100 * n + m)
        paths = {}
        for kind, s in (("robust", spec), ("gaussian", gaussian_variant(spec))):
            p = folder / f"{spec['name']}-{kind}.yaml"
            p.write_text(yaml.safe_dump(s))
            paths[kind] = p
        out[spec["name"]] = paths
    out["ac9"] = {"robust": ROOT / "configs/thesis/ch3_ex2_ac9.yaml"}
    out["cart3"] = {"robust": ROOT / "configs/examples/cart3.yaml",
                    "gaussian": ROOT / "configs/examples/cart3_gaussian.yaml"}
    return out


def start(design, ctrl, problem) -> np.ndarray:  # noqa: ANN001
    """The first of ``s·x̄`` (x̄ the spec's x₀, else ``(1, −1, 1, …)``; s = 1, 0.8, 0.6, …)
    where the online problem is feasible: a state away from the terminal set, so the QP's
    constraints are active, and the same for every method up to the scale."""
    sign = np.where(np.arange(problem.n) % 2 == 0, 1.0, -1.0)
    base = np.asarray(problem.x0, dtype=float) if problem.x0 is not None else sign
    for s in (1.0, 0.8, 0.6, 0.4, 0.2, 0.1):
        x = s * base
        ctrl.reset(x[None, :], [np.random.default_rng(0)])
        if int(ctrl.step(0, x[None, :]).status[0]) == SolveStatus.OPTIMAL.code:
            return x
    return np.zeros(problem.n)


def measure(path: Path, method: str, reps: int, runs: int, steps: int) -> dict:
    """Design ``reps`` times (median), then a short closed loop for the online step."""
    problem = load_problem(path, method=method)
    fn = design_function(method)
    times, design = [], None
    for _ in range(reps):
        t = time.perf_counter()
        design = fn(problem)
        times.append(time.perf_counter() - t)
    ctrl = build_controller(design)
    x0 = start(design, ctrl, problem)
    res = run_closed_loop(design, x0, steps=steps, runs=runs, seed=0, controller=ctrl)
    return {"design_s": statistics.median(times),
            "facets": {k: S.n_facets for k, S in design.sets.items()},
            "rows": design.qp_size.get("inequalities"),
            "step_ms": 1e3 * float(np.median(res.solve_time_s)),
            "ok": design.ok}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default=None, help="comma-separated case names (default all)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--steps", type=int, default=30)
    args = ap.parse_args()
    methods = args.methods.split(",")
    with tempfile.TemporaryDirectory() as tmp, threadpool_limits(limits=1):
        table = cases(Path(tmp))
        names = args.cases.split(",") if args.cases else list(table)
        print(f"{'case':14} {'method':20} {'design s':>9} {'rows':>6} {'step ms':>8}  facets")
        rows_of: dict[tuple[str, str], int] = {}
        for name in names:
            for method in methods:
                kind = "gaussian" if method.startswith("smpc") else "robust"
                path = table[name].get(kind)
                if path is None:
                    continue
                try:
                    r = measure(path, method, args.reps, args.runs, args.steps)
                except UmpcError as exc:
                    print(f"{name:14} {method:20} {'—':>9} {'—':>6} {'—':>8}  "
                          f"{type(exc).__name__}: {exc.message[:90]}")
                    continue
                rows_of[name, method] = r["rows"]
                ratio = ""
                rigid = method in ("tube-rigid", "tube-mayne-langson")
                if rigid and (name, "tube-tvcs") in rows_of:
                    ratio = f"  ({r['rows'] / rows_of[name, 'tube-tvcs']:.2f}× tvcs rows)"
                facets = " ".join(f"{k}={v}" for k, v in r["facets"].items())
                print(f"{name:14} {method:20} {r['design_s']:9.3f} {r['rows']:6d} "
                      f"{r['step_ms']:8.3f}  {facets}{ratio}{'' if r['ok'] else '  CHECK FAILED'}",
                      flush=True)


if __name__ == "__main__":
    main()
