"""Shared constructions of the chapter-3 online problems in condensed form (``v = Kz + c``)."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.condensed import Prediction, nominal_cost, predict, stage_rows
from umpc_cli.core.controllers.parametric import ParametricController
from umpc_cli.core.synthesis.registry import Design


def prediction_of(design: Design) -> Prediction:
    """The condensed prediction of a design's problem (``A_K`` from ``design.K``)."""
    p = design.problem
    return predict(p.A + p.B @ design.K, p.B, design.K, p.N)


def full_cost(design: Design, pred: Prediction) -> np.ndarray:
    """``V_N = [z₀; c]ᵀ H [z₀; c]``, cost (3.26)."""
    p = design.problem
    return nominal_cost(pred, p.Q, p.R, design.P)


def split_cost(Hf: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """For a fixed z₀ = p: ``½cᵀ(2H_cc)c + (2H_cz p)ᵀc`` → returns ``(2H_cc, 2H_cz)``."""
    return 2 * Hf[n:, n:], 2 * Hf[n:, :n]


def stage_block(design: Design, pred: Prediction) -> np.ndarray:
    """``(N, n_Y, n + Nm)`` rows of ``c_iᵀz_k + d_iᵀv_k``."""
    Y = design.data["Y"]
    return stage_rows(pred, Y.C, Y.D)


def quadratic_value(Hf: np.ndarray, z0: np.ndarray, c: np.ndarray) -> float:
    """``V_N`` at ``(z₀, c)``."""
    d = np.concatenate([z0, c])
    return float(d @ Hf @ d)


class FreeInitialState(ParametricController):
    """Methods with ``d = (z₀, c)`` and ``p = x`` (this chapter, [13])."""

    Hf: np.ndarray

    def parameter(self, i: int, x: np.ndarray) -> np.ndarray:
        return x

    def decode(self, d: np.ndarray, p: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        n = x.size
        return d[:n], d[n:], quadratic_value(self.Hf, d[:n], d[n:])


class FixedInitialState(ParametricController):
    """Methods with ``d = c`` and ``p = z₀`` given ([11] and nominal: z₀ = x; [12]: z₀ = z₁*)."""

    Hf: np.ndarray

    def parameter(self, i: int, x: np.ndarray) -> np.ndarray:
        return x

    def decode(self, d: np.ndarray, p: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        return p, d, quadratic_value(self.Hf, p, d)
