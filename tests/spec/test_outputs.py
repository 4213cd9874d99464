"""``outputs: {C, D?, names?, units?}`` (y = Cx + Du, default y = x) and
``constraints.output``: a set on y, lowered to the stage rows H_y C x + H_y D u ≤ h (3.3)."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from umpc_cli.cli.app import main
from umpc_cli.spec import load_problem

EX31 = Path(__file__).parents[2] / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def _ex31_with_output() -> dict[str, Any]:
    """Ex. 3.1 with its row x₂ ≤ 2 written as an output constraint on y = x₂."""
    d = yaml.safe_load(EX31.read_text())
    d["name"] = "ex31-output"
    d["constraints"]["state"]["polytope"] = {"A": [[1, 0], [-1, 0], [0, 1], [0, -1]],
                                             "b": [100, 100, 100, 100]}
    d["outputs"] = {"C": [[0, 1]], "names": ["speed"], "units": ["m/s"]}
    d["constraints"]["output"] = {"box": {"lower": [-np.inf], "upper": [2]}}
    return d


def _write(tmp_path: Path, d: dict[str, Any], name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d).replace("-.inf", "-.inf"))
    return p


def test_output_rows_are_the_lowered_set(tmp_path: Path) -> None:
    d = _ex31_with_output()
    d["outputs"] = {"C": [[0, 1], [1, 1]], "D": [[0], [2]]}
    d["constraints"]["output"] = {"polytope": {"A": [[1, 0], [0, 1], [0, -3]],
                                               "b": [2, 5, 4]}}
    p = load_problem(_write(tmp_path, d))
    C, D, b = p.output_rows()
    np.testing.assert_allclose(C, [[0, 1], [1, 1], [-3, -3]])
    np.testing.assert_allclose(D, [[0], [2], [-6]])
    np.testing.assert_allclose(b, [2, 5, 4])
    Y = p.stage_constraints()
    out = [i for i, lab in enumerate(Y.labels) if lab.startswith("output[")]
    assert len(out) == 3
    np.testing.assert_allclose(Y.C[out] * b[:, None], C)
    np.testing.assert_allclose(Y.D[out] * b[:, None], D)
    assert p.output_map.names == ("y1", "y2")


def test_default_output_is_the_state(tmp_path: Path) -> None:
    d = _ex31_with_output()
    del d["outputs"]
    d["constraints"]["output"] = {"box": {"lower": [-np.inf, -np.inf], "upper": [np.inf, 2]}}
    p = load_problem(_write(tmp_path, d))
    C, D, b = p.output_rows()
    np.testing.assert_allclose(C, [[0, 1]])
    np.testing.assert_allclose(D, [[0]])
    assert p.output_map.names == ("x1", "x2")


def test_an_output_row_designs_and_simulates_like_the_state_row(tmp_path: Path) -> None:
    """x₂ ≤ 2 as an output row gives Ex. 3.1's design and closed loop exactly (from
    x₀ = (−12, 0), where the bound x₂ ≤ 2 is active), and without the bound they differ."""
    d = _ex31_with_output()
    d["simulation"]["x0"] = [-12.0, 0.0]
    spec = _write(tmp_path, d)
    rows = yaml.safe_load(EX31.read_text())
    rows["simulation"]["x0"] = [-12.0, 0.0]
    free = copy.deepcopy(d)
    del free["constraints"]["output"]
    args = ["--runs", "30", "--steps", "12", "--quiet"]
    assert main(["simulate", str(spec), "-o", str(tmp_path / "y"), *args]) == 0
    assert main(["simulate", str(_write(tmp_path, rows, "x.yaml")), "-o", str(tmp_path / "x"),
                 *args]) == 0
    assert main(["simulate", str(_write(tmp_path, free, "f.yaml")), "-o", str(tmp_path / "f"),
                 *args]) == 0
    a, b, f = (json.loads((tmp_path / k / "simulation.json").read_text()) for k in "yxf")
    assert a["mean_cost"] == pytest.approx(b["mean_cost"], rel=1e-9)
    assert abs(f["mean_cost"] - b["mean_cost"]) > 1e-3 * b["mean_cost"]  # the bound binds
    assert a["output_violation_rate"] == [0.0] * 12 and a["max_excess"]["output"] == 0.0
    assert "output" in a["chance_constraints"] and "output" not in b["chance_constraints"]
    assert a["names"]["outputs"] == ["speed"] and a["units"]["outputs"] == ["m/s"]
    assert main(["design", str(spec), "-o", str(tmp_path / "y"), "--quiet"]) == 0
    design = json.loads((tmp_path / "y" / "design.json").read_text())
    assert design["outputs"]["set"] == {"A": [[1.0]], "b": [2.0]}
    assert main(["report", str(tmp_path / "y"), "--quiet"]) == 0
    html = (tmp_path / "y" / "report.html").read_text()
    assert "Output trajectories" in html and "speed [m/s]" in html


def test_output_violations_are_counted(tmp_path: Path) -> None:
    """nominal ignores w: pushed to x₂ = 2 by the cost, the disturbance takes y = x₂ over
    the output bound; simulation.json counts it under ``output`` and the verdict fails."""
    d = _ex31_with_output()
    d["controller"] = {"method": "nominal"}
    d["simulation"]["x0"] = [-12.0, 0.0]
    out = tmp_path / "o"
    rc = main(["simulate", str(_write(tmp_path, d)), "-o", str(out), "--runs", "40",
               "--steps", "20", "--quiet"])
    doc = json.loads((out / "simulation.json").read_text())
    assert max(doc["output_violation_rate"]) > 0 and doc["max_excess"]["output"] > 0
    assert rc == 1 and not doc["chance_constraints"]["output"]["met"]
    assert doc["mission_success_rate"] < 1


BAD = [
    (lambda d: d["outputs"].update(C=[[0, 1, 0]]), "outputs.C", "expected 2 columns"),
    (lambda d: d["outputs"].update(D=[[0], [1]]), "outputs.D", "expected 1 rows"),
    (lambda d: d["outputs"].update(D=[[0, 1]]), "outputs.D", "expected 1 columns"),
    (lambda d: d["outputs"].update(names=["a", "b"]), "outputs.names", "expected 1 entries"),
    (lambda d: d["outputs"].update(units=[]), "outputs.units", "expected 1 entries"),
    (lambda d: d["constraints"].update(output={"box": {"lower": [-1, -1], "upper": [1, 1]}}),
     "constraints.output.box.lower", "expected 1 entries"),
    (lambda d: d["constraints"].update(output={"box": {"lower": [0.5], "upper": [1]}}),
     "constraints.output.box.lower", "must be < 0"),
    (lambda d: d["constraints"].update(output={"ellipsoid": {"shape": [[1]]}}),
     "constraints.output.ellipsoid", "not polytopic"),
    (lambda d: d.update(outputs={"D": [[1]]}), "outputs.C", "required key is missing"),
]


@pytest.mark.parametrize(("edit", "field", "message"), BAD)
def test_bad_outputs_are_exit_2_naming_the_field(tmp_path: Path, capsys, edit, field: str,  # noqa: ANN001
                                                 message: str) -> None:
    d = copy.deepcopy(_ex31_with_output())
    edit(d)
    spec = _write(tmp_path, d)
    for cmd in ("validate", "simulate"):
        argv = [cmd, str(spec)] + (["-o", str(tmp_path / "o")] if cmd != "validate" else [])
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert field in err and message in err, err
        assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # before any work


@pytest.mark.parametrize("method", ["smpc-ppi", "smpc-prs", "mwcc-dp"])
def test_methods_without_mixed_rows_refuse_output_constraints(tmp_path: Path, capsys,  # noqa: ANN001
                                                              method: str) -> None:
    d = _ex31_with_output()
    d["controller"] = {"method": method}
    assert main(["validate", str(_write(tmp_path, d))]) == 2
    err = capsys.readouterr().err
    assert "constraints.output" in err and "mixed rows" in err, err
