"""A robust method given a law whose support is not inside W says so at design time, and
the runs count every drawn w outside W (issue 19, item 3)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
GAUSS = "distribution: {type: gaussian, mean: [0, 0], cov: [[0.0025, 0], [0, 0.0025]]}"


def _spec(tmp_path: Path, law: str, extra: str = "") -> Path:
    spec = tmp_path / "ex31.yaml"
    spec.write_text(EX31.read_text().replace("distribution: {type: uniform}", law + extra))
    return spec


def _check(out: Path) -> dict:
    doc = json.loads((out / "design.json").read_text())
    return next(c for c in doc["checks"] if c["name"].startswith("disturbance law supported"))


def test_a_gaussian_with_a_box_w_gives_the_cross(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["design", str(_spec(tmp_path, GAUSS)), "-o", str(out), "--quiet"]) == 1
    c = _check(out)
    assert not c["ok"] and "unbounded support" in c["detail"]


def test_a_declared_confidence_region_passes_and_says_with_what_probability(
        tmp_path: Path) -> None:
    out = tmp_path / "out"
    spec = _spec(tmp_path, GAUSS, "\n  set_probability: 0.95")
    assert main(["design", str(spec), "-o", str(out), "--quiet"]) == 0
    c = _check(out)
    assert c["ok"] and "probability ≥ 0.95^T" in c["detail"] and c["value"] == 0.95


def test_a_law_on_w_passes(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["design", str(EX31), "-o", str(out), "--quiet"]) == 0
    assert _check(out)["ok"]


def test_runs_count_w_outside_w(tmp_path: Path) -> None:
    out = tmp_path / "out"
    main(["simulate", str(EX31), "-o", str(out), "--runs", "100", "--steps", "10",
          "--disturbance", "gaussian", "--quiet"])
    doc = json.loads((out / "simulation.json").read_text())
    w = np.load(out / "trajectories.npz")["w"]
    outside = np.any(np.abs(w) > 0.1, axis=-1)  # W is the box |w_i| ≤ 0.1
    d = doc["disturbance_outside"]
    assert d["steps"] == outside.sum(axis=0).tolist() and d["runs"] == outside.any(1).sum()
    assert d["runs"] > 0 and d["source"] == "--disturbance gaussian"
    main(["simulate", str(EX31), "-o", str(out), "--runs", "100", "--steps", "10",
          "--disturbance", "vertices", "--quiet"])
    doc = json.loads((out / "simulation.json").read_text())
    assert doc["disturbance_outside"]["runs"] == 0  # on W's vertices: inside, exactly


def test_w_equals_e_d_is_tested_on_d(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["simulate", str(ROOT / "configs" / "examples" / "cart3_force.yaml"), "-o",
                 str(out), "--runs", "50", "--steps", "10", "--quiet"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    assert doc["disturbance_outside"]["runs"] == 0
    assert len(doc["disturbance_outside"]["steps"]) == 10
