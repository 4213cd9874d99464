"""``tube-mayne-langson``: Mayne & Langson (2001), ch. 3 ref. [12].

``z₀ = z₁*`` (the previous nominal prediction one step ahead; ``z₀ = x`` at the start),
stage constraints tightened by the rigid cross-section S, terminal ``z_N ∈ Z_f``.
"""

from __future__ import annotations

from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.tube import design_rigid

METHOD = "tube-mayne-langson"


@register(METHOD)
def design(problem: Problem) -> Design:
    """S and Z_f (Table 3.1 row [12]); QP size of Table 3.2."""
    n, m, N = problem.n, problem.m, problem.N
    return design_rigid(problem, METHOD, lambda n_S, n_Zf, n_Y: {
        "variables": N * n + N * m, "equalities": N * n, "inequalities": n_Zf + N * n_Y})
