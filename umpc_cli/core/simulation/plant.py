"""A plant of the user's own in the closed loop: ``x_{k+1} = f(x_k, u_k, w_k, k)`` in place of
the model ``x_{k+1} = A x_k + B u_k + w_k`` (issue 21, item 7).

The function is user code, passed in through the API (never read from a spec). The closed
loop calls it once per step: per run (``f(x (n,), u (m,), w (n,), k) -> (n,)``, the
contract's signature) or, when it says it is ``vectorized``, once for all runs
(``f(X (R, n), U (R, m), W (R, n), k) -> (R, n)``). Whatever it raises or returns that is not
a finite next state of the right shape is a :class:`~umpc_cli.errors.PlantError` (exit 2)
naming the call, the step and the run. The design's guarantees are for the model only: with
a user plant, the closed loop's numbers are measured, not guaranteed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from umpc_cli.errors import PlantError

PlantFunction = Callable[[np.ndarray, np.ndarray, np.ndarray, int], Any]
"""``plant(x, u, w, k) -> x_next``."""


@dataclass(frozen=True, eq=False)
class UserPlant:
    """The user's ``plant(x, u, w, k) -> x_next``; ``vectorized``: called with all runs at
    once, (R, n), (R, m), (R, n) → (R, n)."""

    fn: PlantFunction
    vectorized: bool = False

    @property
    def name(self) -> str:
        return getattr(self.fn, "__qualname__", None) or type(self.fn).__name__

    def step(self, X: np.ndarray, U: np.ndarray, W: np.ndarray, k: int, first_run: int = 0
             ) -> np.ndarray:
        """The next states (R, n) of the runs ``first_run …`` from X (R, n), U (R, m), W (R, n)
        at step k; the arguments are copies (the plant may not alter the trajectories)."""
        R, n = X.shape
        if self.vectorized:
            out = self._call(X.copy(), U.copy(), W.copy(), k, None)
            return self._checked(out, (R, n), k, None, first_run)
        nxt = np.empty((R, n))
        for j in range(R):
            out = self._call(X[j].copy(), U[j].copy(), W[j].copy(), k, first_run + j)
            nxt[j] = self._checked(out, (n,), k, first_run + j, first_run)
        return nxt

    def _where(self, k: int, run: int | None) -> str:
        call = "plant(X, U, W, k), vectorized" if self.vectorized else "plant(x, u, w, k)"
        return f"{call} [{self.name}] at step k={k}" + ("" if run is None else f", run {run}")

    def _call(self, x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int, run: int | None
              ) -> Any:  # noqa: ANN401
        try:
            return self.fn(x, u, w, k)
        except Exception as exc:  # user code: any failure is the plant's, named as such
            raise PlantError(f"{self._where(k, run)} raised {type(exc).__name__}: "
                             f"{str(exc)[:300]}", call=self.name, step=k, run=run) from exc

    def _checked(self, out: Any, shape: tuple[int, ...], k: int,  # noqa: ANN401
                 run: int | None, first_run: int) -> np.ndarray:
        where = self._where(k, run)
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise PlantError(f"{where} returned {type(out).__name__} {_short(out)}; expected "
                             f"an array of shape {shape}", call=self.name, step=k,
                             run=run) from None
        if arr.shape != shape:
            raise PlantError(f"{where} returned shape {arr.shape}; expected {shape} (the "
                             "next state x_{k+1})", call=self.name, step=k, run=run)
        bad = ~np.isfinite(arr)
        if bad.any():
            row = run if run is not None else first_run + int(np.argwhere(bad)[0][0])
            value = arr if run is not None else arr[row - first_run]
            raise PlantError(f"{_at(where, run, row)} returned non-finite values "
                             f"{value.tolist()}; the next state must be finite",
                             call=self.name, step=k, run=row)
        return arr


def _at(where: str, run: int | None, row: int) -> str:
    return where if run is not None else f"{where} (run {row})"


def _short(value: Any) -> str:  # noqa: ANN401
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
