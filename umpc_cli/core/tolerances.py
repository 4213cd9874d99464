"""Numerical tolerances, in one frozen object passed explicitly (never a global)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Tolerances:
    """Thresholds used by checks and solvers.

    Attributes
    ----------
    feasibility:
        Absolute slack allowed on a linear inequality (in the units of its row, rows are
        normalized to right-hand side 1 where the thesis does so).
    optimality:
        Relative KKT residual / duality gap accepted from an LP or QP solver.
    containment:
        Margin allowed when testing set inclusion or invariance.
    symmetry:
        Relative asymmetry ``‖M − Mᵀ‖ / ‖M‖`` allowed for Q, R, P.
    riccati:
        Relative DARE residual accepted.
    stability_margin:
        ``ρ(A_K) ≤ 1 − stability_margin`` is required for "strictly stable".
    """

    feasibility: float = 1e-7
    optimality: float = 1e-6
    containment: float = 1e-7
    symmetry: float = 1e-9
    riccati: float = 1e-8
    stability_margin: float = 1e-9


DEFAULT_TOLERANCES = Tolerances()
