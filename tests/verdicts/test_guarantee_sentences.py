"""smpc-mwps's a-priori guarantee is true as written for each pools mode, and the
certificate's own guarantee sentence says it is conditional on the design seed and pool
(issue 19, item 6)."""

from __future__ import annotations

import json
from pathlib import Path

from umpc_cli.cli.app import main

SPEC = (Path(__file__).resolve().parents[2] / "configs" / "thesis"
        / "ch7_mwps_double_integrator.yaml")


def _certificate(tmp_path: Path, pools: str | None) -> dict:
    spec = tmp_path / f"s_{pools}.yaml"
    text = SPEC.read_text()
    if pools is not None:
        text = text.replace("beta: 1.0e-6}", f"beta: 1.0e-6, pools: {pools}}}")
        assert f"pools: {pools}" in text
    spec.write_text(text)
    out = tmp_path / f"o_{pools}"
    assert main(["verify-mwps", str(spec), "-o", str(out), "--missions", "300"]) in (0, 1)
    return json.loads((out / "certificate.json").read_text())


def test_fixed_pools_state_no_a_priori_guarantee(tmp_path: Path) -> None:
    doc = _certificate(tmp_path, None)  # the default: fixed
    g = doc["method_guarantee"]
    assert g["pools"] == "fixed" and g["applies"] is False and g["confidence"] is None
    assert "does not apply" in g["statement"] and "with probability" not in g["statement"]
    assert "conditional on the design seed 0" in doc["guarantee"]
    assert "pool" in doc["guarantee"]


def test_per_mission_pools_keep_the_scenario_statement(tmp_path: Path) -> None:
    doc = _certificate(tmp_path, "per-mission")
    g = doc["method_guarantee"]
    assert g["applies"] is True and g["confidence"] == 1 - 1e-6
    assert "afresh" in g["statement"] and "pools: per-mission" in g["statement"]
    assert "conditional on the design seed" not in doc["guarantee"]
