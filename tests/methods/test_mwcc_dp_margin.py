"""mwcc-dp's design margin ε′ < ε: claims hold in continuous state, checks fail honestly."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest
from scipy import stats

from umpc_cli.core.synthesis.methods import mwcc_dp as method
from umpc_cli.core.synthesis.mwcc_dp.margin import check_seed, design_risk, headroom
from umpc_cli.spec import load_problem

THESIS = Path(__file__).resolve().parents[2] / "configs" / "thesis"


def test_headroom_and_design_risk_by_hand() -> None:
    z = stats.norm.ppf(0.99)
    assert headroom(0.1, 20_000, 0.99) == pytest.approx(2 * z * math.sqrt(0.09 / 20_000))
    assert design_risk(0.1, 4e-4, 0.01) == pytest.approx(0.1 - 4e-4 - 0.01)
    assert design_risk(0.1, -1.0, 0.01) == pytest.approx(0.09)  # a gain off-grid is not used
    assert check_seed(0) != 0 and check_seed(0) == check_seed(0) != check_seed(1)


def coarse(**grid):  # noqa: ANN003, ANN201
    p = load_problem(THESIS / "ch6_binding.yaml")
    g = {"states": 61, "inputs": 11, "check_missions": 4000, **grid}
    return replace(p, options={**p.options, "grid": g})


def checks(d) -> dict:  # noqa: ANN001
    return {c.name.split(" on a ×")[0]: c for c in d.checks}


def test_coarse_binding_design_meets_one_minus_eps_everywhere() -> None:
    d = method.design_mwcc_dp(coarse())
    dp, c = d.info["dp"], checks(d)
    alpha = 1 - dp["risk"]
    assert dp["design_risk"] < dp["risk"]
    for name in ("LP policy MWPS ≥ 1 − ε on the grid", "LP policy MWPS ≥ 1 − ε",
                 "LP policy MWPS ≥ 1 − ε in continuous state (Monte Carlo)"):
        assert c[name].ok and c[name].value >= alpha, name
    assert d.info["mwps_guarantee"]["mwps"] == alpha


def test_designing_without_the_margin_fails_the_checks(monkeypatch: pytest.MonkeyPatch) -> None:
    """At ε′ = ε + 0.005 the grid MWPS is ≈ 1 − ε − 0.005: the grid check must fail on its
    own (a tolerance of 1e-2 below 1 − ε would pass it), and so must the continuous ones."""
    monkeypatch.setattr(method, "design_risk", lambda eps, loss, room: eps + 0.005)
    d = method.design_mwcc_dp(coarse())
    c = checks(d)
    alpha = 1 - d.info["dp"]["risk"]
    grid = c["LP policy MWPS ≥ 1 − ε on the grid"]
    assert alpha - 0.01 < grid.value < alpha and not grid.ok
    assert not c["LP policy MWPS ≥ 1 − ε in continuous state (Monte Carlo)"].ok
    assert not d.ok


def test_discretization_check_fails_on_a_grid_too_coarse() -> None:
    d = method.design_mwcc_dp(coarse(states=15, inputs=5))
    c = checks(d)["MWPS discretization error"]
    assert c.value > 0.01 and not c.ok
