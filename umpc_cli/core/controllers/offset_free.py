"""Offset-free MPC for tracking (``feedback.offset_free``, nominal): the estimator of the
model augmented with integrating disturbances, and the online problem of
:mod:`.tracking` in the coordinates moved by the estimate (Maeder, Borrelli & Morari,
Automatica 45, 2009; :mod:`umpc_cli.core.synthesis.offset_free`).

Per run and step k, with ``ξ̂_k = (x̂_k, d̂_k)`` and the measurement ``y_k``:

1. ``x' = x̂ − X_d d̂``, the setpoint ``r' = r − Y_d d̂`` and its target ``θ_r(r')``;
2. the QP of nominal MPC for tracking at ``p = (x', θ_r, d̂)``, its stage rows moved by
   ``(C_Y X_d + D_Y U_d) d̂`` (the constraints hold for the model's predictions of x and u);
3. ``u = u' + U_d d̂``;
4. ``ξ̂_{k+1} = A_a ξ̂_k + B_a u_k + L (y_k − C_a ξ̂_k)`` (predictor form, ``ξ̂_0 = (x₀, 0)``).

Without ``measurement`` the controller reads the state: ``y = x`` (C = I, exact). With it,
the closed loop hands it ``y = C x + v`` and this estimator is the loop's only one (no
:class:`~umpc_cli.core.controllers.output_feedback.OutputFeedbackController` around it);
``estimate`` / ``next_estimate`` are x̂_k and x̂_{k+1}, as there.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import StepResult
from umpc_cli.core.controllers.parametric import ParametricController, ParametricQP
from umpc_cli.core.controllers.tracking import NominalTracking, tracking_qp
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.synthesis.tracking import Target, TrackingDesign


def offset_free_qp(design: Design) -> tuple[ParametricQP, np.ndarray, np.ndarray]:
    """The nominal tracking QP (:func:`tracking_qp`, ``z₀ = x``) with the parameter ``d̂``
    appended: its N stage blocks' right-hand sides move by ``(C_Y X_d + D_Y U_d) d̂``; the
    terminal rows ``(z_N', θ) ∈ Ω_λ`` stay in the moved coordinates."""
    qp, H, S_t = tracking_qp(design, free_start=False)
    of = design.data["offset_free"]
    Y = design.data["Y"]
    N = design.problem.N
    move = Y.C @ of.shift.X_d + Y.D @ of.shift.U_d  # (n_Y, n_d)
    stage_rows = N * Y.n_rows
    G_d = np.vstack([np.tile(move, (N, 1)), np.zeros((qp.G.shape[0] - stage_rows, of.n_d))])
    F = np.hstack([qp.F, np.zeros((qp.F.shape[0], of.n_d))])
    return ParametricQP(qp.H, F, qp.G, qp.h, np.hstack([qp.G_p, G_d]), qp.shift), H, S_t


class OffsetFreeTracking(NominalTracking):
    """Nominal MPC for tracking on the estimate ``(x̂, d̂)`` (module docstring)."""

    has_plan = False  # the plan depends on the estimator's memory

    def __init__(self, design: Design) -> None:
        qp, self.H, self.S_t = offset_free_qp(design)
        ParametricController.__init__(self, design, qp)
        self.tracking: TrackingDesign = design.data["tracking"]
        self.reference = design.problem.reference
        self._targets: dict[tuple[float, ...], Target] = {}
        of = design.data["offset_free"]
        self.of = of
        self.n = design.problem.n
        self.theta_r = self.target_at(0).theta
        self._theta_runs = np.zeros((0, self.theta_r.size))
        self.reads_y = design.problem.measurement is not None  # else y = x
        self.estimate = self.next_estimate = np.zeros((0, self.n))

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001
        super().reset(X0, rngs)
        X0 = np.atleast_2d(np.asarray(X0, dtype=float))
        self.xi = np.hstack([X0, np.zeros((len(X0), self.of.n_d))])  # ξ̂_0 = (x₀, 0)
        self.estimate = self.next_estimate = self.xi[:, :self.n]

    def measure(self, X: np.ndarray) -> np.ndarray:
        """The measured outputs y: given as such with a measurement, else of the states X
        (y = C x, C = I)."""
        return X if self.reads_y else X @ self.of.C.T

    def parameters(self, Xs: np.ndarray) -> np.ndarray:
        return np.hstack([Xs, self._theta_runs, self.xi[:, self.n:]])

    def step(self, k: int, X: np.ndarray) -> StepResult:
        of, n = self.of, self.n
        d_hat = self.xi[:, n:]
        r = np.asarray(self.reference.at(k), dtype=float)
        self._theta_runs = np.stack([self.target_for(r - of.shift.Y_d @ d).theta
                                     for d in d_hat])
        Xs = self.xi[:, :n] - d_hat @ of.shift.X_d.T  # x' = x̂ − X_d d̂
        res = super(NominalTracking, self).step(k, Xs)  # the parametric step at p(x')
        U = res.u + d_hat @ of.shift.U_d.T
        Z = None if res.z is None else res.z + d_hat @ of.shift.X_d.T
        y = self.measure(X)
        self.estimate = self.xi[:, :n]
        self.xi = (self.xi @ of.A_a.T + U @ of.B_a.T
                   + (y - self.xi @ of.C_a.T) @ of.L.T)
        self.next_estimate = self.xi[:, :n]
        return StepResult(U, Z, res.status, res.value, res.solve_time_s, res.fallbacks)

    def decode(self, D: np.ndarray, P: np.ndarray, X: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return super().decode(D, P[:, :P.shape[1] - self.of.n_d], X)
