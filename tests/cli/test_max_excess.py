"""simulation.json's ``max_excess``: how far outside its constraints any point went, so that
a violation rate caused by rounding (a state 1e-15 past a bound) is told from a real one."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.cli.app import main
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.simulation.summary import max_excess, violations

EX31 = Path(__file__).resolve().parents[2] / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def test_max_excess_by_hand() -> None:
    box = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    X = np.array([[[0.5, 0.0], [1.25, -0.1]], [[0.0, -1.5], [1.0, 1.0]]])
    assert max_excess(box, X) == 0.5  # -1.5 is 0.5 below the bound -1
    assert max_excess(box, X[:, :1][:1]) == 0.0  # inside: floored at 0
    assert max_excess(box, np.array([[1.0, 1.0]])) == 0.0  # on the bound: no excess
    assert max_excess(None, X) is None
    assert max_excess(box, np.empty((0, 2))) == 0.0
    assert (max_excess(box, X) > 0) == bool(violations(box, X).any())


def test_rounding_violations_show_their_size(tmp_path: Path,
                                              capsys) -> None:  # noqa: ANN001
    """x₀ drawn up to the velocity bound of Ex. 3.1 under worst-case disturbances: the tube
    keeps x in 𝕏 in exact arithmetic, and what floating point adds is ~1e-15."""
    spec = tmp_path / "ex31_box.yaml"
    spec.write_text(EX31.read_text().replace(
        "x0: [48.5, -8.4]", "x0: {uniform: {box: {lower: [-5, 1.5], upper: [5, 2]}}}"))
    out = tmp_path / "out"
    # a hard constraint violated at any excess is a negative verdict (issue 19): exit 1
    assert main(["simulate", str(spec), "--runs", "400", "--steps", "5",
                 "--disturbance", "vertices", "-o", str(out)]) == 1
    doc = json.loads((out / "simulation.json").read_text())
    rate, excess = max(doc["state_violation_rate"]), doc["max_excess"]["state"]
    assert rate > 0 and 0 < excess < 1e-12  # violations at any excess, and how small
    (reason,) = doc["verdict"]["reasons"]
    assert reason["claim"].startswith("state constraints") and "max excess" in reason["detail"]
    assert doc["max_excess"]["input"] == 0.0
    out = capsys.readouterr()
    assert "max state excess" in out.out + out.err, out
