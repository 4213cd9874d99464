"""Offset-free tracking: integrating disturbances in the estimator, their estimate in the
target calculation (Pannocchia & Rawlings, AIChE J. 49, 2003; Maeder, Borrelli & Morari,
Automatica 45, 2009).

The model is augmented with ``n_d`` constant disturbances ``d⁺ = d``:

    [x; d]⁺ = [[A, B_d], [0, I]] [x; d] + [B; 0] u,      y = [C, C_d] [x; d] (+ v),

``disturbance_model: input`` is ``B_d = B, C_d = 0``, ``output`` is ``B_d = 0, C_d = I``.
The augmented pair is detectable iff (A, C) is and ``rank [[A − I, B_d], [C, C_d]] = n + n_d``
(Pannocchia & Rawlings 2003, Lemma 1), which needs ``n_d ≤ p``.

Target with the estimate d̂ (Maeder et al. 2009, (7)): ``(A − I) x_s + B u_s = −B_d d̂`` and
``H (C x_s + C_d d̂) = r``, the tracked outputs ``C_t = H C`` being measured ones. With the
shift ``(x_d, u_d) = (X_d d̂, U_d d̂)``, one solution of ``(A − I) X_d + B U_d = −B_d``, the
steady states are ``(X_d d̂ + M_x θ, U_d d̂ + M_u θ)`` — the disturbance-free ones of
:mod:`.tracking`, moved — and the target calculation is the disturbance-free one for the
shifted setpoint ``r − (C_t X_d + H C_d) d̂``. In the moved coordinates ``x' = x − X_d d̂``,
``u' = u − U_d d̂`` the model is ``x'⁺ = A x' + B u'`` again, so the online problem of MPC for
tracking is unchanged but for its stage rows, whose right-hand sides move by
``(C_Y X_d + D_Y U_d) d̂``.

Offset-free (Maeder et al. 2009, Lemma 1 and Theorem 1): if the closed loop settles (u,
x̂, d̂ constant) with the online problem solved at its target and the observer's innovation
``y − C x̂ − C_d d̂`` is zero, then ``H y = r``: the measured tracked outputs sit at r whatever
constant disturbance or model mismatch settled there. With ``n_d = p`` the innovation of a
settled observer is zero (its d-rows ``L_d (y − C_a ξ̂) = 0`` with ``L_d`` p × p
invertible); with ``n_d < p`` (the input model with the state measured) it is zero only for
mismatches the model can explain (``simulation.json`` reports the offset either way).
Certainty equivalence: no constraint guarantee.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.problem import DisturbanceModel, Problem
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError

RANK_TOL = 1e-9
"""Relative singular-value threshold of the rank tests."""

DISTURBANCE_VARIANCE = 1.0
"""The Kalman gain's random-walk variance of each integrating disturbance, relative to the
mean variance of w (``tr Q_w / n``): d̂ is trusted to move as fast as w does."""


def disturbance_model(kind: str | None, A: np.ndarray, B: np.ndarray, C: np.ndarray,
                      Bd: np.ndarray | None = None, Cd: np.ndarray | None = None
                      ) -> DisturbanceModel:
    """The model ``input`` (B_d = B, C_d = 0), ``output`` (B_d = 0, C_d = I) or the given
    matrices."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if kind == "input":
        return DisturbanceModel(B.copy(), np.zeros((p, m)), "input")
    if kind == "output":
        return DisturbanceModel(np.zeros((n, p)), np.eye(p), "output")
    return DisturbanceModel(np.asarray(Bd, dtype=float), np.asarray(Cd, dtype=float),
                            "matrices")


def _rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > RANK_TOL * max(1.0, s[0])))


def augmented(A: np.ndarray, B: np.ndarray, C: np.ndarray, dm: DisturbanceModel
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A_a, B_a, C_a)`` of the augmented model (module docstring)."""
    n, nd = A.shape[0], dm.n_d
    A_a = np.block([[A, dm.Bd], [np.zeros((nd, n)), np.eye(nd)]])
    B_a = np.vstack([B, np.zeros((nd, B.shape[1]))])
    return A_a, B_a, np.hstack([C, dm.Cd])


def offset_free_rank(A: np.ndarray, C: np.ndarray, dm: DisturbanceModel) -> int:
    """``rank [[A − I, B_d], [C, C_d]]`` (n + n_d is required)."""
    n = A.shape[0]
    return _rank(np.block([[A - np.eye(n), dm.Bd], [C, dm.Cd]]))


def check_offset_free(A: np.ndarray, C: np.ndarray, dm: DisturbanceModel,
                      field: str = "feedback.offset_free") -> None:
    """Refuse a disturbance model the estimator cannot tell from the state: ``n_d ≤ p`` and
    ``rank [[A − I, B_d], [C, C_d]] = n + n_d`` (Pannocchia & Rawlings 2003, Lemma 1).

    Raises
    ------
    AssumptionError
        Naming ``field``, with the rank found.
    """
    n, p, nd = A.shape[0], C.shape[0], dm.n_d
    if nd > p:
        raise AssumptionError(
            f"{dm.kind} disturbance model: n_d = {nd} integrating disturbances but only "
            f"p = {p} measured outputs; at most p can be estimated", check=field)
    rank = offset_free_rank(A, C, dm)
    if rank < n + nd:
        raise AssumptionError(
            f"{dm.kind} disturbance model: the augmented system is not detectable: "
            f"rank [[A − I, B_d], [C, C_d]] = {rank} < n + n_d = {n + nd} (Pannocchia & "
            "Rawlings 2003, Lemma 1): a constant d cannot be told from a steady state of x"
            + ("; with A having an eigenvalue 1 (an integrator) the output model is not "
               "detectable: use disturbance_model: input" if dm.kind == "output" else ""),
            check=field)


@dataclass(frozen=True, eq=False)
class SteadyShift:
    """``X_d`` (n × n_d), ``U_d`` (m × n_d) with ``(A − I) X_d + B U_d = −B_d``, and the
    tracked outputs' shift ``Y_d = C_t X_d + D_t U_d + H C_d`` (p_t × n_d)."""

    X_d: np.ndarray
    U_d: np.ndarray
    Y_d: np.ndarray


def steady_shift(A: np.ndarray, B: np.ndarray, dm: DisturbanceModel, C: np.ndarray,
                 C_t: np.ndarray, D_t: np.ndarray, field: str = "feedback.offset_free"
                 ) -> SteadyShift:
    """The minimum-norm ``(X_d, U_d)`` and ``H`` with ``C_t = H C`` (module docstring).

    Raises
    ------
    AssumptionError
        No steady state under some d (``B_d`` outside the range of ``[A − I, B]``), a tracked
        output that is not a combination of the measured ones (``C_t ≠ H C``), or one that
        reads u (``D_t ≠ 0``: its measured value is not known).
    """
    n = A.shape[0]
    M = np.hstack([A - np.eye(n), B])
    sol = np.linalg.lstsq(M, -dm.Bd, rcond=None)[0]
    scale = 1.0 + float(np.abs(dm.Bd).max(initial=0.0))
    if np.abs(M @ sol + dm.Bd).max(initial=0.0) > 1e-9 * scale:
        raise AssumptionError(
            f"{dm.kind} disturbance model: some constant d leaves the model without a "
            "steady state (B_d is not in the range of [A − I, B]); choose B_d inside it",
            check=field)
    if np.abs(D_t).max(initial=0.0) > 0.0:
        raise AssumptionError(
            "offset-free tracking needs tracked outputs that are measured: a tracked output "
            "reads u (D ≠ 0 in outputs)", check=field)
    H = np.linalg.lstsq(C.T, C_t.T, rcond=None)[0].T  # C_t = H C
    if np.abs(H @ C - C_t).max(initial=0.0) > 1e-9 * (1.0 + float(np.abs(C_t).max())):
        raise AssumptionError(
            "offset-free tracking needs every tracked output to be a combination of the "
            "measured outputs (C_t = H C): a tracked output is not measured", check=field)
    X_d, U_d = sol[:n], sol[n:]
    return SteadyShift(X_d, U_d, C_t @ X_d + D_t @ U_d + H @ dm.Cd)


@dataclass(frozen=True, eq=False)
class OffsetFreeDesign:
    """What the offset-free controller needs (:mod:`umpc_cli.core.controllers.offset_free`):
    the disturbance model, the steady shift, the augmented model ``(A_a, B_a, C_a)``, its
    observer gain ``L`` ((n + n_d) × p, Kalman) and ``ρ(A_a − L C_a)``, the measurement
    matrix C."""

    model: DisturbanceModel
    shift: SteadyShift
    C: np.ndarray
    A_a: np.ndarray
    B_a: np.ndarray
    C_a: np.ndarray
    L: np.ndarray
    rho: float
    rank: int

    @property
    def n_d(self) -> int:
        return self.model.n_d

    def as_dict(self) -> dict:
        """design.json ``offset_free``."""
        return {"disturbance_model": self.model.kind, "n_d": self.n_d,
                "Bd": self.model.Bd.tolist(), "Cd": self.model.Cd.tolist(),
                "C": self.C.tolist(), "L": self.L.tolist(), "rank": self.rank,
                "spectral_radius": self.rho, "X_d": self.shift.X_d.tolist(),
                "U_d": self.shift.U_d.tolist(), "Y_d": self.shift.Y_d.tolist(),
                "guarantee": "certainty equivalence on (x̂, d̂): zero steady offset of the "
                             "measured tracked outputs when the closed loop settles with "
                             "zero innovation, which n_d = p ensures (Maeder et al. 2009); "
                             "no constraint guarantee"}


def design_offset_free(problem: Problem) -> tuple[OffsetFreeDesign, list[Check]]:
    """The augmented estimator (steady-state Kalman gain, :mod:`.observer`) and the steady
    shift of ``problem.offset_free``. It reads ``y = C x + v`` with a ``measurement`` (the
    one estimator of the loop: ofb's observer of x alone is not used; the Kalman gain
    weighs v by its covariance R_v), else the state (y = x, C = I, exact).

    Raises
    ------
    AssumptionError
        The detectability condition fails (the rank test, and PBH on the augmented pair
        ``(C_a, A_a)`` itself), or the shift does not exist (:func:`check_offset_free`,
        :func:`steady_shift`).
    """
    from umpc_cli.core.synthesis.observer import (
        check_schur,
        covariance,
        kalman_gain,
        undetectable,
    )
    from umpc_cli.core.synthesis.tracking import tracked_outputs

    A, B, n = problem.A, problem.B, problem.n
    dm = problem.offset_free
    assert dm is not None
    meas = problem.measurement
    C = np.eye(n) if meas is None else meas.C
    p = C.shape[0]
    check_offset_free(A, C, dm)
    C_t, D_t = tracked_outputs(problem)
    shift = steady_shift(A, B, dm, C, C_t, D_t)
    A_a, B_a, C_a = augmented(A, B, C, dm)
    bad = undetectable(A_a, C_a)
    if bad:  # implied by (A, C) detectable and the rank test; checked on the pair itself
        raise AssumptionError(
            f"{dm.kind} disturbance model: the augmented pair (C_a, A_a) is not detectable: "
            f"mode(s) λ = {', '.join(f'{m:.4g}' for m in bad)} unseen in y (PBH test)",
            check="feedback.offset_free")
    Q_w = covariance(problem.distribution, problem.W, n) if meas is None or meas.Q_w is None \
        else meas.Q_w
    R_v = np.zeros((p, p)) if meas is None or meas.R_v is None else meas.R_v
    q_d = DISTURBANCE_VARIANCE * max(float(np.trace(Q_w)) / n, 1e-12)
    Q_a = np.block([[Q_w, np.zeros((n, dm.n_d))],
                    [np.zeros((dm.n_d, n)), q_d * np.eye(dm.n_d)]])
    L = kalman_gain(A_a, C_a, Q_a, R_v)
    rho = check_schur(A_a, C_a, L, "feedback.offset_free")
    rank = offset_free_rank(A, C, dm)
    checks = [
        Check("offset-free: augmented system detectable", True, float(rank),
              f"rank [[A − I, B_d], [C, C_d]] = {rank} = n + n_d ({dm.kind} model, n_d = "
              f"{dm.n_d}, p = {p}" + ("" if meas is None else ", C = measurement.C")
              + "; PBH on (C_a, A_a): no unseen mode |λ| ≥ 1; Pannocchia & Rawlings 2003, "
              "Lemma 1)", "feedback.offset_free"),
        Check("offset-free: estimator A_a − L C_a Schur", rho < 1.0, rho,
              f"ρ(A_a − L C_a) = {rho:.4g} (steady-state Kalman gain of the augmented model)",
              "feedback.offset_free"),
    ]
    return OffsetFreeDesign(dm, shift, C, A_a, B_a, C_a, L, rho, rank), checks
