"""The predicted tube of thesis Fig. 3.2 from the artifacts: plans in trajectories.npz and
the cross-sections S̃_k rebuilt from design.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.cli.app import main
from umpc_cli.core.sets.basic import Box, reachable_set
from umpc_cli.report.html import build_report
from umpc_cli.report.sections import cross_sections

EX31 = Path(__file__).resolve().parents[2] / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def test_cross_sections_match_the_support_functions_of_3_11(tmp_path: Path) -> None:
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 0
    d = json.loads((tmp_path / "design.json").read_text())
    secs = cross_sections(d, 10)
    A_K = np.asarray(d["system"]["A"]) + np.asarray(d["system"]["B"]) @ np.asarray(d["K"])
    W = Box([-0.1, -0.1], [0.1, 0.1])
    Y = np.random.default_rng(0).standard_normal((50, 2))
    for k in (1, 4, 10):
        exact = reachable_set(A_K, W, k).support(Y)
        assert np.allclose((Y @ secs[k].T).max(axis=1), exact, atol=1e-12)


def test_report_draws_the_predicted_tube(tmp_path: Path) -> None:
    args = [str(EX31), "-o", str(tmp_path), "--quiet"]
    assert main(["design", *args]) == 0
    assert main(["simulate", *args, "--runs", "10"]) == 0
    t = np.load(tmp_path / "trajectories.npz")
    c, x = t["plan_centre"], t["x"][0]
    assert c.shape == (20, 11, 2)
    assert np.allclose(c[:, 0], x[:-1])  # the tube starts at the measured state
    html = build_report(tmp_path).path.read_text()
    assert "Predicted tube at step 5" in html
    assert "time-varying cross-sections" in html
