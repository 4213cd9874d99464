"""``tube-tvcs``: tube MPC with time-varying cross-sections (thesis ch. 3, the improved
method). Offline: ``X_f`` only (Table 3.1); online: the QP (3.24) with cost (3.26)."""

from __future__ import annotations

from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.tube import design_time_varying

METHOD = "tube-tvcs"


@register(METHOD)
def design(problem: Problem) -> Design:
    """X_f (Assumption 3.3), f (3.18), g (3.20); QP size of Table 3.2 ("This chapter")."""
    n, m, N = problem.n, problem.m, problem.N
    return design_time_varying(problem, METHOD, lambda n_f, n_Y: {
        "variables": (N + 1) * n + N * m, "equalities": N * n,
        "inequalities": 2 * n_f + N * n_Y})
