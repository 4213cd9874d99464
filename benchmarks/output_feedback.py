"""Output-feedback benchmark (issue 21): Ex. 3.1 with y = x₁ + v, |v| ≤ 0.1
(``configs/examples/ex31_output_feedback.yaml``), every tube method and nominal.

For each method:

1. ``--runs`` × ``--steps`` (default 10⁴ × 50) from x₀ = (10, 0) under worst-case draws,
   w uniform on the 4 vertices of W and v on the 2 vertices of V: true-state and input
   violations, infeasible steps, how often e = x − x̂ left E, the largest |e|;
2. the effective domain: the share of a grid over [−60, 60] × [−12, 12] where the online
   problem is feasible at x̂₀ = x₀, against the full-state design of the same spec (no
   ``measurement``): the shrink is the estimation-error set's price;
3. design time (least of 3) and the online step (closed-loop wall time per run and step,
   1000 runs × 50 steps after a warm-up, w and v from the spec's laws; least of 3) against
   the full-state design (issue targets: ≤ 3× and ≤ 2×).

``--poles 0.6 0.5`` replaces the default Kalman gain by the gain placing eig(A − LC) there
(``feedback.L: {poles: [...]}``): a slower observer with a smaller W̄ = L (CE ⊕ V), which
keeps more of the domain on this example.

``--stochastic`` (issue 21 item 4): smpc-ppi and smpc-prs with y = x₁ + v,
``configs/examples/ex31_{ppi,prs}_output_feedback.yaml`` (w, v Gaussian for ppi; truncated to
boxes for prs, which needs bounded w and v), ``--runs`` × 40 steps from x₀ = (−8, 0) with the
spec's laws: per-stage violation frequency of the TRUE state and of u, the worst stage with
its Clopper–Pearson 99 % upper bound against the level ε, the tightening of x₂ ≤ 2, and the
same for the full-state design of the same spec (x read, no ``measurement``); design time
(least of 3) and the online step (least of 3) against full state.

Run: ``python benchmarks/output_feedback.py`` (``--runs 1000`` for a quick look).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.distributions import VerticesOf
from umpc_cli.core.output_feedback import noiseless_output
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis import output_feedback as ofs
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

SPEC = Path(__file__).resolve().parents[1] / "configs" / "examples" / "ex31_output_feedback.yaml"
METHODS = ("tube-tvcs", "tube-rigid", "tube-mayne-langson", "tube-chisci", "nominal")


def timed_design(problem, output_feedback: bool, repeat: int = 3):  # noqa: ANN001, ANN201
    """The design and its least wall time over ``repeat`` runs."""
    fn = design_function(problem.method)
    best, d = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        d = ofs.design(problem, fn) if output_feedback else fn(problem)
        best = min(best, time.perf_counter() - t)
    return d, best


def domain(d, grid: np.ndarray) -> float:  # noqa: ANN001
    """Share of the grid points where the online problem is feasible (x̂₀ = x₀)."""
    ctrl = build_controller(d)
    ctrl.reset(grid, [np.random.default_rng(0) for _ in range(len(grid))])
    return float(np.mean(np.asarray(ctrl.step(0, noiseless_output(d.problem, grid)).status)
                         == 0))


def step_time(d, x0: np.ndarray, runs: int = 1000, steps: int = 50,  # noqa: ANN001
              repeat: int = 3) -> float:
    """Wall time per run and step of the closed loop (``runs`` × ``steps`` from x₀, the
    spec's laws; with output feedback the noise, the observer update and the method's
    step at x̂), after one warm-up run (the online laws cache their regions); least of
    ``repeat``."""
    run_closed_loop(d, x0, steps=steps, runs=runs, seed=1)
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        run_closed_loop(d, x0, steps=steps, runs=runs, seed=1)
        best = min(best, (time.perf_counter() - t) / (runs * steps))
    return best


def monte_carlo(d, x0, runs: int, steps: int, chunk: int = 1000) -> dict:  # noqa: ANN001
    p = d.problem.plant
    W = VerticesOf(p.W.vertices())
    viol = infeasible = outside = 0
    emax = np.zeros(p.n)
    E = d.sets.get("E")
    for first in range(0, runs, chunk):
        r = min(chunk, runs - first)
        res = run_closed_loop(d, x0, steps=steps, runs=r, seed=0, first_run=first,
                              disturbance=W)
        viol += int(((res.x[:, 1:] @ p.X.A.T > p.X.b).any(axis=2)).sum()
                    + ((res.u @ p.U.A.T > p.U.b).any(axis=2)).sum())
        infeasible += int((res.status != 0).sum())
        e = res.x - res.xhat
        emax = np.maximum(emax, np.abs(e).max(axis=(0, 1)))
        if E is not None:
            outside += int((np.max(e @ E.A.T - E.b, axis=-1) > 1e-9).sum())
    return {"violations": viol, "infeasible": infeasible,
            "error_outside": outside if E is not None else None, "max_abs_e": emax}


EXAMPLES = SPEC.parent
STOCHASTIC = {"smpc-ppi": EXAMPLES / "ex31_ppi_output_feedback.yaml",
              "smpc-prs": EXAMPLES / "ex31_prs_output_feedback.yaml"}


def stage_frequencies(d, x0, runs: int, steps: int, chunk: int = 2000  # noqa: ANN001
                      ) -> dict:
    """Per-stage violation counts of the true x (k = 1..steps) and of u (k = 0..steps−1)
    under the spec's laws of w and v, and the worst stage's Clopper–Pearson upper bound."""
    from umpc_cli.core.verification.stats import clopper_pearson_upper

    p = d.problem.plant
    kx, ku = np.zeros(steps, int), np.zeros(steps, int)
    infeasible = 0
    x2max = -np.inf
    for first in range(0, runs, chunk):
        r = min(chunk, runs - first)
        res = run_closed_loop(d, x0, steps=steps, runs=r, seed=0, first_run=first)
        kx += (res.x[:, 1:] @ p.X.A.T > p.X.b).any(axis=2).sum(axis=0)
        ku += (res.u @ p.U.A.T > p.U.b).any(axis=2).sum(axis=0)
        infeasible += int((res.status != 0).sum())
        x2max = max(x2max, float(res.x[:, :, 1].max()))
    return {"x": kx / runs, "u": ku / runs, "infeasible": infeasible, "x2max": x2max,
            "x_cp": clopper_pearson_upper(int(kx.max()), runs, 0.99),
            "u_cp": clopper_pearson_upper(int(ku.max()), runs, 0.99)}


def stochastic(args) -> None:  # noqa: ANN001
    from umpc_cli.core.synthesis.methods.smpc_ppi import risks

    steps = 40
    rows = []
    for method, spec in STOCHASTIC.items():
        p = load_problem(spec)
        x0 = np.asarray(p.x0, dtype=float)
        full, t_full = timed_design(replace(p, measurement=None), output_feedback=False)
        of, t_of = timed_design(p, output_feedback=True)
        mc_of = stage_frequencies(of, x0, args.runs, steps)
        mc_full = stage_frequencies(full, x0, args.runs, steps)
        s_full, s_of = step_time(full, x0, steps=steps), step_time(of, x0, steps=steps)
        eps_x, eps_u = risks(p)
        rows.append((method, eps_x, eps_u, mc_full, mc_of, full, of, t_full, t_of, s_full,
                     s_of))
        print(f"{method}: done", flush=True)
    print(f"\nEx. 3.1, y = x1 + v, {args.runs} runs x {steps} steps from x0 = (-8, 0), the "
          "spec's laws (ppi: Gaussian w, v; prs: truncated to |w_i|, |v| <= 0.1)\n")
    print("| method | design | worst-stage true-x violation (CP 99 % upper) | worst-stage u "
          "violation (CP) | level ε_x / ε_u | max x₂ (bound 2) | h on x₂ ≤ 2 | infeasible "
          "| design [s] | online step [µs] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for method, ex, eu, mf, mo, full, of, tf, to, sf, so in rows:
        for name, mc, d, t, st in (("full state", mf, full, tf, sf),
                                   ("y = x₁ + v", mo, of, to, so)):
            # ppi: h(R_x, M_xᵀf) of (4.26); prs: the first step's h(R_p, f) (+ h(AE, f))
            h = np.asarray(d.tightening.get("h_x", d.tightening.get("h_R_p")))
            h2 = float(h[2]) if h.size > 2 else float("nan")
            print(f"| {method} | {name} | {mc['x'].max():.4f} ({mc['x_cp']:.4f}) | "
                  f"{mc['u'].max():.4f} ({mc['u_cp']:.4f}) | {ex:g} / "
                  f"{'hard' if eu is None else f'{eu:g}'} | {mc['x2max']:.3f} | {h2:.3f} | "
                  f"{mc['infeasible']} | {t:.2f} | {st * 1e6:.1f} |")
        print(f"| {method} | OF / full | | | | | | | {to / tf:.2f}× | {so / sf:.2f}× |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--poles", type=float, nargs=2, default=None)
    ap.add_argument("--stochastic", action="store_true",
                    help="smpc-ppi and smpc-prs with stochastic output feedback")
    args = ap.parse_args()
    if args.stochastic:
        stochastic(args)
        return
    base = load_problem(SPEC, method="tube-rigid")
    meas = base.measurement
    worst = replace(meas, noise=VerticesOf(meas.V.vertices()))  # v on ±0.1
    if args.poles is not None:
        from umpc_cli.core.synthesis.observer import place

        worst = replace(worst, poles=np.array(args.poles),
                        L=place(base.A, meas.C, np.array(args.poles)))
    x0 = np.asarray(base.x0, dtype=float)
    g1, g2 = np.meshgrid(np.linspace(-60, 60, 49), np.linspace(-12, 12, 25))
    grid = np.column_stack([g1.ravel(), g2.ravel()])
    rows = []
    for method in METHODS:
        p = replace(base.with_method(method), measurement=worst)
        full_p = replace(p, measurement=None)
        full, t_full = timed_design(full_p, output_feedback=False)
        of, t_of = timed_design(p, output_feedback=True)
        mc = monte_carlo(of, x0, args.runs, args.steps)
        dom_full, dom_of = domain(full, grid), domain(of, grid)
        # the online step under the spec's laws of w AND v (the Monte Carlo above draws v
        # on its vertices: a worst case that sends x̂ through more of the online law's
        # regions than the full-state loop, whose w is the spec's, visits)
        spec_noise = replace(of, problem=replace(of.problem, measurement=meas))
        s_full, s_of = step_time(full, x0), step_time(spec_noise, x0)
        rows.append((method, mc, dom_full, dom_of, t_full, t_of, s_full, s_of))
        print(f"{method}: done", flush=True)
    gain = "Kalman L" if args.poles is None else f"L placing eig(A − LC) at {args.poles}"
    print(f"\nEx. 3.1, y = x1 + v, |v| <= 0.1, {gain}; {args.runs} runs x {args.steps} steps, "
          "vertex w and v, x0 = (10, 0)\n")
    print("| method | true-state/input violations | infeasible steps | e left E | max |e| "
          "(x1, x2) | domain full → output feedback | design full / OF [s] (×) "
          "| online step full / OF [µs] (×) |")
    print("|---|---:|---:|---:|---|---|---|---|")
    for method, mc, df, do, tf, to, sf, so in rows:
        e = ", ".join(f"{v:.3f}" for v in mc["max_abs_e"])
        out = "—" if mc["error_outside"] is None else str(mc["error_outside"])
        print(f"| {method} | {mc['violations']} | {mc['infeasible']} | {out} | {e} | "
              f"{df:.3f} → {do:.3f} ({do / df:.2f}) | {tf:.2f} / {to:.2f} ({to / tf:.2f}×) | "
              f"{sf * 1e6:.1f} / {so * 1e6:.1f} ({so / sf:.2f}×) |")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()
