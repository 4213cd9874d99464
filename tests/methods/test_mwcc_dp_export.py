"""The mwcc-dp policies exported in design.json are the ones the controller runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.cli.app import main
from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.spec import load_problem

CFG = Path(__file__).resolve().parents[2] / "configs" / "thesis" / "ch6_binding.yaml"


def test_exported_tables_drive_the_controller(tmp_path: Path) -> None:
    assert main(["design", str(CFG), "-o", str(tmp_path), "--quiet"]) == 0
    t = json.loads((tmp_path / "design.json").read_text())["dp"]["tables"]
    states, inputs = np.asarray(t["states"]), np.asarray(t["inputs"])
    design = design_function("mwcc-dp")(load_problem(CFG))
    for name in ("lagrangian", "unconstrained"):
        design.data["policy"] = name
        ctrl = build_controller(design)
        table = np.asarray(t[name]["safe_action"])
        safe = np.abs(states[:, 0]) <= 1.0  # 𝕊 = [−1, 1]
        X = states[safe]
        ctrl.reset(X, [np.random.default_rng(0)] * len(X))
        for k in (1, 5):
            u = ctrl.step(k, X).u
            assert np.allclose(u, inputs[table[k][safe]])
    lp = t["lp"]
    assert len(lp["randomized"]) == json.loads(
        (tmp_path / "design.json").read_text())["dp"]["policies"]["lp"]["randomized_pairs"]
    for row in lp["randomized"]:
        assert abs(sum(row["probabilities"]) - 1.0) < 1e-9
