"""``tube-rigid``: Mayne, Seron & Raković (2005), ch. 3 ref. [13].

``x − z₀ ∈ S`` with S an outer RPI approximation of the minimal RPI set, stage
constraints tightened by S, terminal ``z_N ∈ Z_f`` (thesis §3.5.1).
"""

from __future__ import annotations

from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.tube import design_rigid

METHOD = "tube-rigid"


@register(METHOD)
def design(problem: Problem) -> Design:
    """S and Z_f (Table 3.1 row [13]); QP size of Table 3.2."""
    n, m, N = problem.n, problem.m, problem.N
    return design_rigid(problem, METHOD, lambda n_S, n_Zf, n_Y: {
        "variables": (N + 1) * n + N * m, "equalities": N * n,
        "inequalities": n_S + n_Zf + N * n_Y})
