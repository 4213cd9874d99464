"""The controller of a rate-augmented design (:mod:`umpc_cli.core.rate`) in x and u."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.protocol import (
    Controller,
    StepResult,
    applied_input,
    input_box,
)
from umpc_cli.core.rate import RateLift


class RateController(Controller):
    """The controller of an augmented design in x and u: ``ξ = (x, u_{k−1})`` goes to the
    method's controller, whose ``Δu`` is added to the remembered ``u_{k−1}``."""

    def __init__(self, design, inner: Controller) -> None:  # noqa: ANN001 - Design
        super().__init__(design)
        self.inner = inner
        self.lift: RateLift = design.problem.rate
        self._box = input_box(self.lift.Delta)
        self._u = np.zeros((0, self.lift.base.m))
        self.chunk_independent = inner.chunk_independent

    def reset(self, X0: np.ndarray, rngs: list[np.random.Generator]) -> None:
        n = self.lift.base.n
        X0 = np.atleast_2d(np.asarray(X0, dtype=float))
        self._u = np.repeat(self.lift.u_prev[None, :], len(X0), axis=0)
        self.inner.reset(np.hstack([X0[:, :n], self._u]), rngs)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        n = self.lift.base.n
        r = self.inner.step(k, np.hstack([np.asarray(X)[:, :n], self._u]))
        self._u = self._u + applied_input(np.asarray(r.u, dtype=float), self._box)
        # z stays the nominal ξ (the x-block is the nominal state; the check (3.39) needs ξ)
        return StepResult(self._u.copy(), r.z, r.status, r.value, r.solve_time_s, r.fallbacks)

    def forget_stats(self) -> None:
        self.inner.forget_stats()

    def chunk_stats(self) -> dict[str, np.ndarray]:
        return self.inner.chunk_stats()


def rate_controller(design, inner: Controller) -> RateController:  # noqa: ANN001 - Design
    """``inner`` wrapped, in a subclass whose ``merge_stats`` is the method's own."""
    cls = type(f"Rate{type(inner).__name__}", (RateController,),
               {"merge_stats": staticmethod(type(inner).merge_stats)})
    return cls(design, inner)
