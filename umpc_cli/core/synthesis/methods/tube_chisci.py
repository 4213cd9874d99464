"""``tube-chisci``: Chisci, Rossiter & Zappa (2001), ch. 3 ref. [11].

``z₀ = x``, ``u_k = K x_k + μ_k``, cost ``Σ μ_kᵀΨμ_k`` with ``Ψ = R + BᵀPB``, stage
tightenings ``f_(k,i)`` and terminal ``z_N ∈ X_f ⊖ S̃_N`` (thesis §3.5.1).
"""

from __future__ import annotations

from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.tube import design_time_varying

METHOD = "tube-chisci"


@register(METHOD)
def design(problem: Problem) -> Design:
    """X_f and the S̃_k tightenings (Table 3.1 row [11]); QP size of Table 3.2."""
    n, m, N = problem.n, problem.m, problem.N
    return design_time_varying(problem, METHOD, lambda n_f, n_Y: {
        "variables": N * m, "equalities": N * n + N * m, "inequalities": n_f + N * n_Y})
