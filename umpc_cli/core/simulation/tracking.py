"""What a closed loop did with its setpoints: tracking error, settling, offset, targets.

For each constant piece ``[a, b)`` of the reference schedule, the target ``y*`` is the
admissible steady output the controller steers to (the target calculation of
:mod:`umpc_cli.core.synthesis.tracking`); the tracked outputs are
``y_k = C_t x_k + D_t u_k`` (k = 0..T−1).

* **Settling step** of a run in a piece: the first step ``k ∈ [a, b)`` from which every
  tracked output stays within :data:`SETTLING_BAND` (2 %) of the piece's step
  ``|y*_i − y_i(a)|`` around ``y*_i`` up to ``b − 1`` (the band is at least
  :data:`BAND_FLOOR` wide); ``None`` if it does not settle in the piece.
* **Settling step within the guaranteed band** (``settling_step_band``): the same, with the
  band ``max(2 % of the step, β_i)``, where ``β_i`` (``guaranteed_band``) is the band the
  method guarantees around its target: ``max_{e ∈ S} |(C_t + D_t K) e|_i``, the projection
  on the tracked output of the tube cross-section the state keeps around the nominal
  (S for the rigid tubes, the limiting cross-section ``X_O ⊇ F_∞`` for the time-varying
  ones; 0 for nominal, which guarantees no band). A run that is "unsettled" at 2 % but
  settled here is inside the irreducible disturbance band, not failing to converge.
* **Steady offset** (per piece; ``steady_offset``: the largest over pieces, also relative to
  ``max(|r_i|, 1)``): ``|mean(y_i) − r_i|`` (and ``− y*_i``) over the last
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
                  "target y* until the piece ends (band ≥ 1e-6); settling_step_band: the "
                  "same within max(2 %, guaranteed_band), the band the method's tube keeps "
                  "around the target (the projection of its cross-section on the output); "
                  "steady offset: |mean y − r| over the last 10 % of the piece, max over runs")

BAND_SETS = ("S", "X_O")
"""The design set whose projection is the guaranteed band, the first present: the rigid
cross-section S, else the limiting cross-section of the time-varying tubes (X_O ⊇ F_∞)."""


def guaranteed_band(design: Design) -> tuple[np.ndarray, str | None]:
    """``β_i = max_{e ∈ E} |(C_t + D_t K) e|_i`` over the design's cross-section E
    (:data:`BAND_SETS`; the deviation of ``y = C_t x + D_t u`` when ``x − z = e`` and
    ``u − v = K e``), in the coordinates the design lives in (ξ with a rate lift); zeros
    and ``None`` when the method keeps no such set (nominal)."""
    C_t, D_t = tracked_outputs(design.problem)
    for name in BAND_SETS:
        E = design.sets.get(name)
        if E is not None:
            G = C_t + D_t @ design.K
            return np.maximum(E.support(G), E.support(-G)), name
    return np.zeros(C_t.shape[0]), None


def tracked_trajectories(design: Design, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``y_k = C_t x_k + D_t u_k`` for k = 0..T−1: (runs, T, p_t)."""
    C_t, D_t = tracked_outputs(design.problem.plant)  # x and u (also with a rate lift)
    T = u.shape[1]
    return x[:, :T] @ C_t.T + u @ D_t.T


def target_path(design: Design, T: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x_s(k), u_s(k))``, k = 0..T−1, in x and u: the admissible target of the setpoint
    in force at step k (with a rate lift the target is ``ξ_s = (x_s, u_s)``, ``Δu_s = 0``)."""
    p, tr = design.problem, design.data["tracking"]
    n, m = p.plant.n, p.plant.m
    X, U = np.empty((T, n)), np.empty((T, m))
    for a, b, r in p.reference.segments(T):
        t = tr.target(r)
        X[a:b] = t.x_s[:n]
        U[a:b] = t.x_s[n:] if p.rate is not None else t.u_s
    return X, U


def settling_steps(y: np.ndarray, target: np.ndarray, a: int, b: int,
                   floor: np.ndarray | None = None) -> np.ndarray:
    """Per run, the settling step in ``[a, b)`` (−1: not settled); with ``floor`` (per
    output) the band is at least that wide (:func:`guaranteed_band`)."""
    seg = y[:, a:b]
    band = np.maximum(SETTLING_BAND * np.abs(target - y[:, a]), BAND_FLOOR)  # (R, p)
    if floor is not None:
        band = np.maximum(band, floor[None, :])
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
    beta, beta_set = guaranteed_band(design)
    for a, b, r in ref.segments(T):
        t = tr.target(r)
        ystar_k[a:b] = t.y_s
        tail = max(1, int(round(TAIL_FRACTION * (b - a))))
        mean_tail = y[:, b - tail:b].mean(axis=1)  # (R, p)
        pieces.append({
            "start": a, "end": b, "r": r.tolist(), "target": t.as_dict(),
            "settling_step": _settling(settling_steps(y, t.y_s, a, b)),
            "settling_step_band": _settling(settling_steps(y, t.y_s, a, b, beta)),
            "offset": {"to_r": np.max(np.abs(mean_tail - r), axis=0).tolist(),
                       "to_target": np.max(np.abs(mean_tail - t.y_s), axis=0).tolist()},
        })
    terr = np.max(np.abs(y - ystar_k[None]), axis=2)
    return {
        "outputs": [labels[i] for i in ref.outputs],
        "output_indices": list(ref.outputs),
        "tolerance": TOLERANCE_TEXT,
        "guaranteed_band": {"half_width": beta.tolist(), "set": beta_set},
        "segments": pieces,
        "targets": [s["target"] for s in pieces],
        "error_per_step": {"mean": err.mean(axis=0).tolist(), "max": err.max(axis=0).tolist()},
        "target_error_per_step": {"mean": terr.mean(axis=0).tolist(),
                                  "max": terr.max(axis=0).tolist()},
        "infeasible_steps": int((status != optimal).sum()),
        "steady_offset": steady_offset(pieces),
    }


def steady_offset(pieces: list[dict]) -> dict:
    """The largest steady offset to r over the pieces: ``to_r`` per tracked output and
    ``relative``, max over pieces and outputs of ``|mean y_i − r_i| / max(|r_i|, 1)``
    (relative to the setpoint, absolute below 1 unit)."""
    to_r = np.max([p["offset"]["to_r"] for p in pieces], axis=0)
    rel = max(float(np.max(np.asarray(p["offset"]["to_r"])
                           / np.maximum(np.abs(np.asarray(p["r"])), 1.0))) for p in pieces)
    return {"to_r": to_r.tolist(), "relative": rel}


def _settling(k: np.ndarray) -> dict:
    """``{per_run, max, median, unsettled_runs}`` of per-run settling steps (−1: never)."""
    settled = k[k >= 0]
    return {"per_run": [None if v < 0 else int(v) for v in k],
            "max": None if settled.size < k.size else int(settled.max()),
            "median": None if settled.size == 0 else float(np.median(settled)),
            "unsettled_runs": int(k.size - settled.size)}
