"""What a closed loop did with its setpoints: tracking error, settling, offset, targets.

For each constant piece ``[a, b)`` of the reference schedule, the target ``y*`` is the
admissible steady output the controller steers to (the target calculation of
:mod:`umpc_cli.core.synthesis.tracking`); the tracked outputs are
``y_k = C_t x_k + D_t u_k`` (k = 0..T−1).

* **Settling step** of a run in a piece: the first step ``k ∈ [a, b)`` from which every
  tracked output stays within :data:`SETTLING_BAND` (2 %) of the piece's step
  ``|y*_i − y_i(a)|`` around ``y*_i`` up to ``b − 1`` (the band is at least
  :data:`BAND_FLOOR` wide); ``None`` if it does not settle in the piece.
* **Steady offset**: ``|mean(y_i) − r_i|`` (and ``− y*_i``) over the last
  :data:`TAIL_FRACTION` of the piece, the largest over runs.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.synthesis.tracking import tracked_outputs

SETTLING_BAND = 0.02
"""Settled: within 2 % of the step size around the target (the issue's "within 2 %")."""

BAND_FLOOR = 1e-6
"""Least half-width of the settling band, for a piece that starts at its target."""

TAIL_FRACTION = 0.1
"""The steady offset is averaged over the last 10 % of a piece (at least one step)."""

TOLERANCE_TEXT = ("settled from the first step after which every tracked output stays "
                  "within 2 % of the piece's step |y* − y(start)| around the admissible "
                  "target y* until the piece ends (band ≥ 1e-6); steady offset: |mean y − r| "
                  "over the last 10 % of the piece, max over runs")


def tracked_trajectories(design: Design, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``y_k = C_t x_k + D_t u_k`` for k = 0..T−1: (runs, T, p_t)."""
    C_t, D_t = tracked_outputs(design.problem.plant)  # x and u (also with a rate lift)
    T = u.shape[1]
    return x[:, :T] @ C_t.T + u @ D_t.T


def settling_steps(y: np.ndarray, target: np.ndarray, a: int, b: int) -> np.ndarray:
    """Per run, the settling step in ``[a, b)`` (−1: not settled)."""
    seg = y[:, a:b]
    band = np.maximum(SETTLING_BAND * np.abs(target - y[:, a]), BAND_FLOOR)  # (R, p)
    inside = np.all(np.abs(seg - target) <= band[:, None, :], axis=2)  # (R, L)
    # the first index after the last step outside the band
    outside = ~inside
    L = seg.shape[1]
    last_out = np.where(outside.any(axis=1), L - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    settled = last_out < L - 1
    return np.where(settled, a + last_out + 1, -1)


def tracking_summary(design: Design, x: np.ndarray, u: np.ndarray, status: np.ndarray,
                     optimal: int) -> dict:
    """The ``tracking`` block of simulation.json (module docstring); ``infeasible_steps``
    counts the (run, step) pairs whose online problem was not solved (status ≠ optimal)."""
    p = design.problem
    ref, tr = p.reference, design.data["tracking"]
    y = tracked_trajectories(design, x, u)
    R, T, _ = y.shape
    labels = p.output_map.names
    r_k = np.stack([ref.at(k) for k in range(T)])  # (T, p_t)
    err = np.max(np.abs(y - r_k[None]), axis=2)  # (R, T)
    pieces, ystar_k = [], np.empty_like(r_k)
    for a, b, r in ref.segments(T):
        t = tr.target(r)
        ystar_k[a:b] = t.y_s
        k = settling_steps(y, t.y_s, a, b)
        tail = max(1, int(round(TAIL_FRACTION * (b - a))))
        mean_tail = y[:, b - tail:b].mean(axis=1)  # (R, p)
        settled = k[k >= 0]
        pieces.append({
            "start": a, "end": b, "r": r.tolist(), "target": t.as_dict(),
            "settling_step": {
                "per_run": [None if v < 0 else int(v) for v in k],
                "max": None if settled.size < R else int(settled.max()),
                "median": None if settled.size == 0 else float(np.median(settled)),
                "unsettled_runs": int(R - settled.size)},
            "offset": {"to_r": np.max(np.abs(mean_tail - r), axis=0).tolist(),
                       "to_target": np.max(np.abs(mean_tail - t.y_s), axis=0).tolist()},
        })
    terr = np.max(np.abs(y - ystar_k[None]), axis=2)
    return {
        "outputs": [labels[i] for i in ref.outputs],
        "output_indices": list(ref.outputs),
        "tolerance": TOLERANCE_TEXT,
        "segments": pieces,
        "targets": [s["target"] for s in pieces],
        "error_per_step": {"mean": err.mean(axis=0).tolist(), "max": err.max(axis=0).tolist()},
        "target_error_per_step": {"mean": terr.mean(axis=0).tolist(),
                                  "max": terr.max(axis=0).tolist()},
        "infeasible_steps": int((status != optimal).sum()),
    }
