"""configs/examples/two_mass_spring.yaml, a user's own 4-state system (two carts and a
spring, a force disturbance on the far cart through ``disturbance.input``): it validates,
designs with every check passing and stays safe under the worst-case (vertex) disturbance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "configs" / "examples" / "two_mass_spring.yaml"


@pytest.mark.parametrize("method", ["tube-tvcs", "tube-rigid"])
def test_two_mass_designs_and_simulates_safely(tmp_path: Path, capsys, method: str) -> None:  # noqa: ANN001
    out = tmp_path / method
    assert main(["design", str(SPEC), "--method", method, "-o", str(out), "--json"]) == 0
    design = json.loads(capsys.readouterr().out)
    assert all(c["ok"] for c in design["checks"]), [c for c in design["checks"] if not c["ok"]]
    assert design["names"]["states"][2] == "cart 2 position" and design["dt"] == 0.1
    assert main(["simulate", str(SPEC), "--method", method, "-o", str(out), "--runs", "20",
                 "--steps", "40", "--disturbance", "vertices", "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["mission_success_rate"] == 1.0
    assert max(sim["state_violation_rate"]) == 0 and max(sim["input_violation_rate"]) == 0
    w = np.load(out / "trajectories.npz")["w"].reshape(-1, 4)
    E = np.array(yaml.safe_load(SPEC.read_text())["disturbance"]["input"]).ravel()
    d = w @ E / (E @ E)  # w = E d with d at the vertices ±0.1 of D
    assert np.allclose(np.abs(d), 0.1) and np.allclose(w, np.outer(d, E), atol=1e-15)
