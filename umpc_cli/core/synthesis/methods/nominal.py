"""``nominal``: certainty-equivalent MPC (thesis §2.1, (2.3)), disturbance ignored.

Terminal set: the maximal PI set of ``x⁺ = A_K x`` inside ``{x : (x, Kx) ∈ Y}``.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.invariant import max_pi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.common import Timer, gains, raise_on_failure
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.verification.checks import Check

METHOD = "nominal"


@register(METHOD)
def design(problem: Problem) -> Design:
    """K, P and the terminal set (2.3e); no tightening."""
    timer = Timer(problem.budget)
    with timer("gains"):
        g = gains(problem)
    checks = list(g.checks)
    raise_on_failure(checks, METHOD)
    Y = problem.stage_constraints()
    eta = Y.eta(g.K)
    n, m, N = problem.n, problem.m, problem.N
    data, sets_info = {"eta": eta, "Y": Y}, {}
    if problem.reference is not None:  # Limon et al. (2008): MPC for tracking, Ω_λ for X_f
        from umpc_cli.core.synthesis.tracking import design_tracking

        with timer("Omega_t (invariant set for tracking)"):
            tr = design_tracking(problem, Y, np.zeros(Y.n_rows), g.K, g.P)
        checks += tr.checks
        raise_on_failure(checks, METHOD)
        sets, sets_info["Omega_t"], data["tracking"] = {"Omega_t": tr.Omega}, tr.info, tr
        size = {"variables": (N + 1) * n + N * m + tr.ss.dim, "equalities": (N + 1) * n,
                "inequalities": tr.Omega.n_facets + N * Y.n_rows}
        info = {"Omega_t_iterations": tr.info["iterations"]}
        if problem.offset_free is not None:  # Maeder et al. (2009): the estimate d̂
            from umpc_cli.core.synthesis.offset_free import design_offset_free

            with timer("offset-free estimator"):
                data["offset_free"], of_checks = design_offset_free(problem)
            checks += of_checks
            raise_on_failure(checks, METHOD)
            info["offset_free"] = data["offset_free"].as_dict()
    else:
        with timer("X_f (maximal PI)"):
            res = max_pi(problem.A + problem.B @ g.K, HPolytope(eta, np.ones(Y.n_rows)),
                         max_iter=int(problem.options.get("max_iterations", 200)), name="X_f")
        X_f = HPolytope(res.set.A / res.set.b[:, None], np.ones(res.set.n_facets))
        checks.append(Check("X_f finitely determined", True, res.iterations,
                            f"{res.iterations} iterations, {X_f.n_facets} facets"))
        sets = {"X_f": X_f}
        size = {"variables": (N + 1) * n + N * m, "equalities": (N + 1) * n,
                "inequalities": X_f.n_facets + N * Y.n_rows}
        info = {"X_f_iterations": res.iterations}
    return Design(
        method=METHOD, problem=problem, K=g.K, P=g.P, sets=sets,
        tightening={}, checks=checks, qp_size=size, sets_info=sets_info,
        timings_s=timer.timings, info=info,
        data=data,
    )
