"""The controller of an output-feedback design (:mod:`umpc_cli.core.output_feedback`): it
reads ``y_k = C x_k + v_k`` and keeps the estimate per run,

    u_k = κ(x̂_k),   x̂_{k+1} = A x̂_k + B u_k + L (y_k − C x̂_k)   (Mayne et al. 2006, (4)),

with κ the method's controller of the x̂-problem and ``x̂₀ = x₀`` (the start is known, so
``e₀ = 0 ∈ E``)."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.protocol import (
    Controller,
    StepResult,
    applied_input,
    input_box,
)


class OutputFeedbackController(Controller):
    """The method's controller on the estimate x̂ (module docstring). ``estimate`` is the
    x̂_k the last step used, ``next_estimate`` the x̂_{k+1} it formed."""

    def __init__(self, design, inner: Controller) -> None:  # noqa: ANN001 - Design
        super().__init__(design)
        self.inner = inner
        lift = design.problem.output_feedback
        base = lift.base
        self._A, self._B, self._C, self._L = base.A, base.B, lift.C, lift.L
        self._box = input_box(base.U)
        self.estimate = np.zeros((0, base.n))
        self.next_estimate = self.estimate
        self.chunk_independent = inner.chunk_independent

    def reset(self, X0: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start from the estimates ``x̂₀ = X0`` (the known initial states)."""
        self.next_estimate = np.atleast_2d(np.asarray(X0, dtype=float)).copy()
        self.estimate = self.next_estimate
        self.inner.reset(self.next_estimate, rngs)

    def step(self, k: int, Y: np.ndarray) -> StepResult:
        """Inputs for the measurements ``Y`` (R, p): the method's law at x̂_k, then the
        observer update with y_k."""
        xh = self.next_estimate
        r = self.inner.step(k, xh)
        u = applied_input(np.asarray(r.u, dtype=float), self._box)
        innov = np.asarray(Y, dtype=float) - xh @ self._C.T
        self.estimate = xh
        self.next_estimate = xh @ self._A.T + u @ self._B.T + innov @ self._L.T
        return StepResult(u, r.z, r.status, r.value, r.solve_time_s, r.fallbacks)

    def forget_stats(self) -> None:
        self.inner.forget_stats()

    def chunk_stats(self) -> dict[str, np.ndarray]:
        return self.inner.chunk_stats()

    def __getattr__(self, name: str):  # noqa: ANN204 - the method's plan() etc.
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)


def output_feedback_controller(design, inner: Controller  # noqa: ANN001 - Design
                               ) -> OutputFeedbackController:
    """``inner`` wrapped, in a subclass whose ``merge_stats`` is the method's own."""
    cls = type(f"OutputFeedback{type(inner).__name__}", (OutputFeedbackController,),
               {"merge_stats": staticmethod(type(inner).merge_stats)})
    return cls(design, inner)
