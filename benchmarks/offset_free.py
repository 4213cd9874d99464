"""Offset-free tracking on a nonlinear plant of our own (issue 21, item 5).

The plant is a DC motor the design does not know: Coulomb friction (smoothed,
0.3 tanh(ω/0.05)), a constant load torque 0.2, a gain 10 % below the model's and an
amplifier that saturates at |u| = 0.9 (the model's limit is 1), integrated with 20 Euler
steps per 0.1 s sample; it is deterministic (the model's w is drawn but not applied). Nominal
MPC for tracking of configs/examples/dc_motor_offset_free.yaml moves the angle 1 rad, then
−0.5 rad at step 200, with and without ``feedback.offset_free: {disturbance_model: input}``
(the same spec otherwise). Printed per run set: simulation.json's
``tracking.steady_offset`` (|mean θ − r| over the last 10 % of each piece, max over runs and
pieces, absolute and relative to max(|r|, 1)), the verdict and the time. Target: ≤ 1e-6
relative with offset-free action; without it, the offset is reported.

    python benchmarks/offset_free.py [--runs 5] [--steps 400]

``--measured``: the same with the angle measured through noise, y = θ + v, v uniform on
±0.01 (configs/examples/dc_motor_offset_free_measured.yaml; the estimator of (x, d) reads y;
without offset_free: nominal's observer of x alone, certainty equivalence). The noise keeps
each run's tail mean off r, so besides the largest steady offset it prints the **bias**:
mean over runs of (mean θ − r over the last 10 % of each piece), with its standard error
over runs, per piece; offset-free action must make it vanish (|bias| within a few standard
errors), without it the bias is the friction's offset.

    python benchmarks/offset_free.py --measured [--runs 200]
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

import umpc

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "configs/examples/dc_motor_offset_free.yaml"
MEASURED = ROOT / "configs/examples/dc_motor_offset_free_measured.yaml"


def motor(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
    """θ' = ω, ω' = (−ω + 1.8 sat₀.₉(u))/0.5 − 0.3 tanh(ω/0.05) − 0.2 (the model: 2 u, no
    friction, no load), 20 Euler steps per sample of 0.1 s; w is not applied."""
    theta, omega = float(x[0]), float(x[1])
    v = min(max(float(u[0]), -0.9), 0.9)
    h = 0.1 / 20
    for _ in range(20):
        theta, omega = theta + h * omega, omega + h * (
            (-omega + 1.8 * v) / 0.5 - 0.3 * np.tanh(omega / 0.05) - 0.2)
    return np.array([theta, omega])


def specs(path: Path = SPEC) -> dict[str, umpc.Spec]:
    """The spec with offset-free action, and the same without it."""
    with_of = umpc.load_spec(path)
    data = copy.deepcopy(with_of.data)
    del data["feedback"]["offset_free"]
    data["name"] = f"{data['name']}-without"
    return {"offset-free": with_of, "without": umpc.Spec.from_dict(data)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--measured", action="store_true",
                    help="y = θ + v, |v| ≤ 0.01: the bias of the offset over runs")
    args = ap.parse_args()
    if args.measured:
        measured(args)
        return
    print(f"{'controller':<12} {'offset θ [rad]':>15} {'relative':>10} {'verdict':>8} "
          f"{'design s':>9} {'sim s':>7}")
    for label, spec in specs().items():
        t = time.perf_counter()
        design = umpc.design(spec)
        t_design = time.perf_counter() - t
        t = time.perf_counter()
        sim = umpc.simulate(design, runs=args.runs, steps=args.steps, seed=0, plant=motor)
        t_sim = time.perf_counter() - t
        off = sim.summary["tracking"]["steady_offset"]
        print(f"{label:<12} {max(off['to_r']):>15.3g} {off['relative']:>10.3g} "
              f"{'ok' if sim.verdict['ok'] else 'negative':>8} {t_design:>9.2f} "
              f"{t_sim:>7.2f}")


def bias(sim: umpc.Simulation, steps: int) -> list[tuple[float, float, float]]:
    """Per piece of the schedule: (r, mean over runs of the tail mean of θ − r, its standard
    error over runs); the tail is the last 10 % of the piece (tracking.steady_offset's)."""
    ref = sim.design.core.problem.reference
    out = []
    for first, end, r in ref.segments(steps):
        tail = max(1, int(round(0.1 * (end - first))))
        dev = sim.x[:, end - tail + 1:end + 1, 0].mean(axis=1) - float(r[0])
        out.append((float(r[0]), float(dev.mean()), float(dev.std(ddof=1) / np.sqrt(dev.size))))
    return out


def measured(args) -> None:  # noqa: ANN001
    runs = max(args.runs, 2)
    print(f"y = θ + v, v uniform on ±0.01; {runs} runs × {args.steps} steps, the motor plant")
    print("| controller | piece r | bias: mean over runs of (tail mean θ − r) | standard "
          "error | largest steady offset (max over runs) | verdict |")
    print("|---|---:|---:|---:|---:|---|")
    for label, spec in specs(MEASURED).items():
        design = umpc.design(spec)
        sim = umpc.simulate(design, runs=runs, steps=args.steps, seed=0, plant=motor)
        off = sim.summary["tracking"]["steady_offset"]
        for r, b, se in bias(sim, args.steps):
            print(f"| {label} | {r:g} | {b:.3g} | {se:.2g} | {max(off['to_r']):.3g} | "
                  f"{'ok' if sim.verdict['ok'] else 'negative'} |")


if __name__ == "__main__":
    main()
