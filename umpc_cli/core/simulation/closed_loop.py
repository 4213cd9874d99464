"""Closed-loop Monte Carlo of ``x⁺ = Ax + Bu + w`` (or of a plant of the user's own,
:mod:`.plant`) under a designed controller.

All runs advance together (one ``Controller.step`` per time step for the whole batch),
so methods that can vectorize across runs do. Disturbances are drawn per run from that
run's own stream (see :mod:`seeding`), and so is x₀ when it is a law
(:mod:`initial_state`): run j's x₀ is a function of (seed, j) alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.controllers.base import (
    Controller,
    applied_input,
    build_controller,
    input_box,
)
from umpc_cli.core.distributions import Distribution
from umpc_cli.core.initial_state import InitialState, initial_states
from umpc_cli.core.problem import Measurement
from umpc_cli.core.seeding import (
    CONTROLLER_STREAM,
    DISTURBANCE_STREAM,
    NOISE_STREAM,
    RunStreams,
    draw_per_run,
)
from umpc_cli.core.simulation.plant import UserPlant
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.errors import AssumptionError


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """Arrays of one batch of runs (R runs, T steps).

    ``x``: (R, T+1, n) with ``x[:, 0] = x₀``; ``u``: (R, T, m); ``w``: (R, T, n);
    ``z``: (R, T, n) nominal states ``z₀`` chosen at each step, or ``None``;
    ``status``: (R, T) ``SolveStatus.code``; ``value``: (R, T) online optimal values;
    ``solve_time_s``: (R, T) online solve + check time attributed to each run.
    With output feedback (``measurement``): ``xhat`` (R, T+1, n) the controller's estimates
    x̂_k (``x̂₀ = x₀``) and ``v`` (R, T, p) the measurement noise of ``y_k = C x_k + v_k``.
    """

    x: np.ndarray
    u: np.ndarray
    w: np.ndarray
    z: np.ndarray | None
    status: np.ndarray
    value: np.ndarray
    solve_time_s: np.ndarray
    fallbacks: int
    first_run: int = 0
    xhat: np.ndarray | None = None
    v: np.ndarray | None = None


def draw_disturbances(dist: Distribution, seed: int, first_run: int, runs: int, steps: int,
                      stream: int = DISTURBANCE_STREAM) -> np.ndarray:
    """``(runs, steps, n)`` disturbances, run i from its own stream."""
    return np.stack(draw_per_run(lambda rng: dist.sample(rng, steps), seed, first_run, runs,
                                 stream))


def draw_noise(meas: Measurement, seed: int, first_run: int, runs: int, steps: int
               ) -> np.ndarray:
    """``(runs, steps, p)`` measurement noise v, run i from its own stream (zero for an
    exact measurement)."""
    if meas.noise is None:
        return np.zeros((runs, steps, meas.p))
    return draw_disturbances(meas.noise, seed, first_run, runs, steps, NOISE_STREAM)


def run_closed_loop(
    design: Design,
    x0: np.ndarray | InitialState,
    *,
    steps: int,
    runs: int,
    seed: int,
    disturbance: Distribution | None = None,
    first_run: int = 0,
    controller: Controller | None = None,
    progress: Callable[[int], None] | None = None,
    plant: UserPlant | None = None,
) -> ClosedLoopResult:
    """Simulate ``runs`` closed-loop trajectories of ``steps`` steps from ``x0``.

    ``x0`` is one state (n,), one per run (runs, n), or a law of x₀
    (:class:`~umpc_cli.core.initial_state.InitialState`: run ``first_run + i``
    draws its own, see :func:`~umpc_cli.core.initial_state.initial_states`).
    ``disturbance`` overrides the
    problem's distribution (e.g. vertices of W). ``progress(k)`` is called after step k.
    ``plant``: the user's ``x_{k+1} = f(x_k, u_k, w_k, k)`` in place of the model
    ``A x_k + B u_k + w_k`` (w_k drawn as for the model).
    With a measurement the controller is given ``y_k = C x_k + v_k``, never x_k (v drawn
    from ``measurement.noise``, run i's own stream).

    Raises
    ------
    AssumptionError
        If there is no distribution to draw w from.
    PlantError
        ``plant`` raised, or returned a next state of the wrong shape or not finite.
    """
    p = design.problem.plant  # in x and u (a rate-augmented design keeps u_{k−1} itself)
    dist = disturbance if disturbance is not None else p.distribution
    if dist is None:
        raise AssumptionError("no disturbance distribution to simulate with",
                              check="disturbance.distribution")
    n, m = p.n, p.m
    X0 = initial_states(x0, seed, first_run, runs)
    if design.problem.rate is not None:  # given ξ₀ = (x₀, u_{−1}): x₀
        X0 = np.atleast_2d(X0)[:, :n]
    X0 = np.broadcast_to(X0, (runs, n)).copy()
    W = draw_disturbances(dist, seed, first_run, runs, steps)
    ctrl = controller if controller is not None else build_controller(design)
    ctrl.reset(X0, RunStreams(seed, first_run, runs, CONTROLLER_STREAM))
    X = np.empty((runs, steps + 1, n))
    X[:, 0] = X0
    U = np.empty((runs, steps, m))
    Z = None
    status = np.empty((runs, steps), dtype=np.int8)
    value = np.empty((runs, steps))
    times = np.empty((runs, steps))
    fallbacks = 0
    AT, BT = p.A.T, p.B.T
    box = input_box(p.U)
    meas = design.problem.measurement
    Vn = XH = None
    if meas is not None:
        Vn = draw_noise(meas, seed, first_run, runs, steps)
        XH = np.empty((runs, steps + 1, n))
        CT = meas.C.T
    for k in range(steps):
        if Vn is not None:
            r = ctrl.step(k, X[:, k] @ CT + Vn[:, k])
            XH[:, k] = ctrl.estimate  # type: ignore[attr-defined]
        else:
            r = ctrl.step(k, X[:, k])
        u = applied_input(r.u, box)  # rounding-level excesses over a box U put on the bound
        U[:, k] = u
        if r.z is not None:
            if Z is None:
                Z = np.full((runs, steps, np.shape(r.z)[-1]), np.nan)  # ξ with a rate lift
            Z[:, k] = r.z
        status[:, k] = r.status
        value[:, k] = r.value
        times[:, k] = r.solve_time_s
        fallbacks += r.fallbacks
        if plant is None:
            X[:, k + 1] = X[:, k] @ AT + u @ BT + W[:, k]
        else:
            X[:, k + 1] = plant.step(X[:, k], u, W[:, k], k, first_run)
        if progress is not None:
            progress(k)
    if XH is not None:
        XH[:, steps] = ctrl.next_estimate  # type: ignore[attr-defined]
    return ClosedLoopResult(X, U, W, Z, status, value, times, fallbacks, first_run, XH, Vn)
