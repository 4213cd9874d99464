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


CERTIFICATE_ROOM = 1e-9
"""Relative room by which a claimed set's right-hand sides are shrunk before it is
certified (rows normalized to b ≈ 1): a set built *inside* its bound by this much is seen
inside it by the independent LPs with a margin ≥ 0, where a set built *on* its bound gives
margins of ±1e-16 and a check could pass only on a tolerance. Far above the rounding of an
LP at a basic solution (≈ 1e-14 here) and far below any printed digit of the thesis."""
