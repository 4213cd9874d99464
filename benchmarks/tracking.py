"""Tracking benchmark (issue 20): setpoints with guarantees, against the issue's targets.

For every receding-horizon method (the four tubes, nominal, smpc-ppi, smpc-prs; smpc-mwps and
mwcc-dp hold one setpoint per mission, tests/tracking/test_tracking_per_mission.py) on the DC
motor of
``configs/examples/dc_motor_tracking.yaml`` and on Example 3.1 (position x1 tracked):

1. r = 1 (Ex. 3.1: x1 = 5) held for ``--runs`` × ``--steps`` (default 10⁴ × 200) with the
   spec's disturbance: settling step (2 % band, ``core/simulation/tracking.py``, and into
   max(2 %, the method's guaranteed band)), steady offset, state/input violations,
   infeasible steps;
2. a change 1 → −0.5 (Ex. 3.1: 5 → −5) at mid-run under worst-case draws (vertices of W);
3. an inadmissible r (outside the output limits): the target it converges to and the
   distance the loop ends at from it;
4. design time (least of 3, process CPU time: on a shared machine the load moves wall
   time by 2×) and median / p95 online step time against the regulation design of the
   same system (issue target: within 2×).

Prints the tracking table (method × example). Run: ``python benchmarks/tracking.py``
(about 10 minutes on one core at the defaults; ``--runs 1000`` for a quick look;
``--methods tube-tvcs,smpc-ppi`` / ``--examples ex3.1`` for some rows).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from umpc_cli.core.distributions import VerticesOf
from umpc_cli.core.problem import Reference
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.simulation.tracking import (
    guaranteed_band,
    settling_steps,
    tracked_trajectories,
)
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[1] / "configs"
EXAMPLES = {
    # name: (spec, tracked output index, r held, (r before, r after) of the change, r outside)
    "dc-motor": (ROOT / "examples" / "dc_motor_tracking.yaml", 0, 1.0, (1.0, -0.5), 2.5),
    "ex3.1": (ROOT / "thesis" / "ch3_ex1_double_integrator.yaml", 0, 5.0, (5.0, -5.0), -150.0),
}
METHODS = ("tube-rigid", "tube-mayne-langson", "tube-tvcs", "tube-chisci", "nominal",
           "smpc-ppi", "smpc-prs")


def design(problem, repeat: int = 3):  # noqa: ANN001, ANN201
    """The design and its least CPU time over ``repeat`` runs (a shared machine's noise)."""
    best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        d = design_function(problem.method)(problem)
        best = min(best, time.process_time() - t)
    return d, best


def violations(p, res) -> int:  # noqa: ANN001
    x_bad = (res.x[:, 1:] @ p.X.A.T > p.X.b).any(axis=2) if p.X is not None else 0
    u_bad = (res.u @ p.U.A.T > p.U.b).any(axis=2) if p.U is not None else 0
    return int(np.sum(x_bad) + np.sum(u_bad))


def simulate(d, x0, runs, steps, seed, disturbance=None, chunk=1000):  # noqa: ANN001, ANN201
    """Chunks of runs (memory), combined: (y tracked, violations, infeasible, step times)."""
    ys, viol, infeasible, times = [], 0, 0, []
    for first in range(0, runs, chunk):
        r = min(chunk, runs - first)
        res = run_closed_loop(d, x0, steps=steps, runs=r, seed=seed, first_run=first,
                              disturbance=disturbance)
        ys.append(tracked_trajectories(d, res.x, res.u))
        viol += violations(d.problem, res)
        infeasible += int((res.status != 0).sum())
        times.append(res.solve_time_s.ravel())
    return np.concatenate(ys), viol, infeasible, np.concatenate(times)


def row(name, method, args) -> dict:  # noqa: ANN001
    spec, out, r_hold, (r_a, r_b), r_out = EXAMPLES[name]
    base = load_problem(spec, method="tube-rigid")  # Ex. 3.1 sets mrpi_epsilon: load as a tube
    base = replace(base.with_method(method), reference=None)
    x0 = np.zeros(base.n)
    reg, t_reg = design(base)
    ref = Reference(np.array([r_hold]), (out,))
    trk, t_trk = design(replace(base, reference=ref))
    # 1. hold r
    y, viol, inf, times = simulate(trk, x0, args.runs, args.steps, args.seed)
    target = trk.data["tracking"].target(np.array([r_hold]))
    k = settling_steps(y, target.y_s, 0, args.steps)
    beta = guaranteed_band(trk)[0]
    kb = settling_steps(y, target.y_s, 0, args.steps, beta)
    tail = max(1, args.steps // 10)
    offset = float(np.max(np.abs(y[:, -tail:].mean(axis=1) - r_hold)))
    within = float(np.max(np.abs(y[:, -tail:] - r_hold)) / abs(r_hold))
    # regulation online time, same runs
    reg_times = simulate(reg, x0 - target.x_s, min(args.runs, 1000),  # the same move, to 0
                         args.steps, args.seed)[3]
    # 2. change mid-run under vertex draws
    half = args.steps // 2
    ch = Reference(np.array([r_a]), (out,), ((0, np.array([r_a])), (half, np.array([r_b]))))
    d_ch = replace(trk, problem=replace(trk.problem, reference=ch))
    vert = VerticesOf(base.W.vertices())
    y2, viol2, inf2, _ = simulate(d_ch, x0, min(args.runs, args.change_runs), args.steps,
                                  args.seed + 1, disturbance=vert)
    t2 = trk.data["tracking"].target(np.array([r_b]))
    k2 = settling_steps(y2, t2.y_s, half, args.steps)
    # 3. inadmissible r
    t3 = trk.data["tracking"].target(np.array([r_out]))
    d_out = replace(trk, problem=replace(trk.problem, reference=Reference(np.array([r_out]),
                                                                          (out,))))
    y3, viol3, inf3, _ = simulate(d_out, x0, 20, args.steps, args.seed + 2)
    return {
        "example": name, "method": method, "r": r_hold,
        "settling_max": None if (k < 0).any() else int(k.max()),
        "unsettled": int((k < 0).sum()), "offset": offset, "band_max": within,
        "band": float(beta[0]), "band_settling_max": None if (kb < 0).any() else int(kb.max()),
        "violations": viol, "infeasible": inf,
        "change": f"{r_a:g}→{r_b:g}", "change_settling_max": None if (k2 < 0).any()
        else int(k2.max() - half), "change_violations": viol2, "change_infeasible": inf2,
        "outside_r": r_out, "outside_target": float(t3.y_s[0]),
        "outside_admissible": t3.admissible,
        "outside_final_gap": float(np.max(np.abs(y3[:, -1, 0] - t3.y_s[0]))),
        "outside_bad": viol3 + inf3,
        "design_s": (t_reg, t_trk), "step_us": (1e6 * np.median(reg_times),
                                                1e6 * np.median(times),
                                                1e6 * np.percentile(reg_times, 95),
                                                1e6 * np.percentile(times, 95)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--change-runs", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--methods", default=",".join(METHODS),
                    help="comma-separated subset of the methods (default: all seven)")
    ap.add_argument("--examples", default=",".join(EXAMPLES),
                    help="comma-separated subset of the examples (default: both)")
    args = ap.parse_args()
    methods, examples = args.methods.split(","), args.examples.split(",")
    for given, known, what in ((methods, METHODS, "method"), (examples, EXAMPLES, "example")):
        unknown = [g for g in given if g not in known]
        if unknown:
            ap.error(f"unknown {what}(s) {', '.join(unknown)}; expected some of "
                     f"{', '.join(known)}")
    rows = []
    with threadpool_limits(1):
        for name in examples:
            for method in methods:
                rows.append(row(name, method, args))
                print(f"done: {name} {method}", flush=True)
    print(f"\n{args.runs} runs × {args.steps} steps (settling: 2 % of the step around the "
          "admissible target; offset: |mean y − r| over the last 10 % of steps, max over runs)")
    print("| example | method | r | settling step (max) | unsettled | guaranteed band | "
          "settling into max(2 %, band) | steady offset | "
          "max |y−r|/|r| (last 10 %) | violations | infeasible steps | change (vertex w) | "
          "settling after change | violations | infeasible steps |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['example']} | {r['method']} | {r['r']:g} | {r['settling_max']} | "
              f"{r['unsettled']} | {r['band']:.3g} | {r['band_settling_max']} | "
              f"{r['offset']:.2e} | {100 * r['band_max']:.2f} % | "
              f"{r['violations']} | {r['infeasible']} | {r['change']} | "
              f"{r['change_settling_max']} | {r['change_violations']} | "
              f"{r['change_infeasible']} |")
    print("\n| example | method | r outside | target (closest admissible) | admissible | "
          "final |y − target| | violations + infeasible |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['example']} | {r['method']} | {r['outside_r']:g} | "
              f"{r['outside_target']:.6g} | {r['outside_admissible']} | "
              f"{r['outside_final_gap']:.2e} | {r['outside_bad']} |")
    print("\n| example | method | design regulation / tracking [s] | ratio | "
          "step median reg / trk [µs] | ratio | p95 reg / trk [µs] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        a, b = r["design_s"]
        m0, m1, p0, p1 = r["step_us"]
        print(f"| {r['example']} | {r['method']} | {a:.3f} / {b:.3f} | {b / a:.2f} | "
              f"{m0:.1f} / {m1:.1f} | {m1 / m0:.2f} | {p0:.1f} / {p1:.1f} |")


if __name__ == "__main__":
    main()
