"""The exact DP/LP optimum (ch. 6) against the scenario SMPC (ch. 7) on one mission.

`configs/examples/mwps_1d_{dp,scenario}.yaml`: s⁺ = s + a + w, w ~ N(0, 0.1²), safe set
[−1, 0.3], ℓ = s² + a², N = 10, MWPS ≥ 0.98. The regulator alone is not safe enough
(unconstrained MWPS 0.973), so the constraint binds. Both controllers meet the MWPS; the
optimum pays for it far less than the scenario MPC, whose tightening is conservative.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.verification.stats import clopper_pearson
from umpc_cli.spec import load_problem

CFG = Path(__file__).resolve().parents[2] / "configs" / "examples"
MISSIONS = 20_000


def _mission_stats(spec: str) -> tuple[dict, float, float, tuple[float, float]]:
    p = load_problem(CFG / spec)
    d = design_function(p.method)(p)
    res = run_closed_loop(d, p.x0, steps=10, runs=MISSIONS, seed=3)
    x, u = res.x[:, :, 0], res.u[:, :, 0]
    P = float(d.P[0, 0]) if d.P is not None else float(np.asarray(p.P)[0, 0])
    J = (x[:, :-1] ** 2 + u**2).sum(axis=1) + P * x[:, -1] ** 2
    safe = ((x[:, 1:] <= 0.3) & (x[:, 1:] >= -1.0)).all(axis=1)
    ci = clopper_pearson(int(safe.sum()), MISSIONS, 0.99)
    return d.info, float(J.mean()), float(2.58 * J.std() / np.sqrt(MISSIONS)), (ci.lower,
                                                                                 ci.upper)


@pytest.mark.slow
def test_exact_optimum_is_cheaper_than_the_scenario_smpc_at_the_same_mwps() -> None:
    info, cost_dp, err_dp, ci_dp = _mission_stats("mwps_1d_dp.yaml")
    dp = info["dp"]["policies"]
    assert dp["unconstrained"]["mwps"] < 0.98 <= dp["lp"]["mwps"]  # binding, met on a margin
    assert dp["lp"]["cost"] <= dp["lagrangian"]["cost"] + 1e-9
    assert abs(cost_dp - dp["lp"]["cost"]) <= err_dp + 2e-3  # MC agrees with the grid
    assert ci_dp[0] >= 0.98  # designed at ε′ < ε: MWPS ≥ 0.98 in closed loop at 99 %
    _, cost_sc, err_sc, ci_sc = _mission_stats("mwps_1d_scenario.yaml")
    assert ci_sc[0] >= 0.98  # the scenario SMPC meets its MWPS too …
    assert cost_sc - err_sc > 1.5 * (cost_dp + err_dp)  # … at a much higher expected cost
