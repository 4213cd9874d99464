"""``measurement: {C, noise}`` (y = C x + v) and ``feedback.L``: the spec fields, their
semantic checks (exit 2 naming the field, before any work) and the core ``Measurement``."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from umpc_cli.cli.app import main
from umpc_cli.core.distributions import LinearMap, UniformOnSet
from umpc_cli.core.sets.basic import Box, LinearImage
from umpc_cli.spec import load_problem

EX31_OF = Path(__file__).parents[2] / "configs" / "examples" / "ex31_output_feedback.yaml"


def ex31_of() -> dict[str, Any]:
    return yaml.safe_load(EX31_OF.read_text())


def write(tmp_path: Path, d: dict[str, Any], name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d))
    return p


def test_measurement_in_the_problem(tmp_path: Path) -> None:
    p = load_problem(EX31_OF)
    meas = p.measurement
    assert meas is not None and meas.p == 1 and not meas.exact
    np.testing.assert_array_equal(meas.C, [[1.0, 0.0]])
    assert isinstance(meas.V, Box) and isinstance(meas.noise, UniformOnSet)
    assert meas.L is None and meas.poles is None  # the Kalman gain, at design time
    d = ex31_of()
    d["measurement"]["noise"] = {"input": [[2.0]], "set": {"box": {"lower": [-0.05],
                                                                   "upper": [0.05]}}}
    d["feedback"]["L"] = [[1.0], [0.3]]
    m2 = load_problem(write(tmp_path, d)).measurement
    assert isinstance(m2.V, LinearImage) and isinstance(m2.noise, LinearMap)
    np.testing.assert_allclose(m2.V.support(np.array([[1.0]])), [0.1])
    np.testing.assert_array_equal(m2.L, [[1.0], [0.3]])
    d["measurement"].pop("noise")
    assert load_problem(write(tmp_path, d)).measurement.exact


def test_poles_are_placed(tmp_path: Path) -> None:
    d = ex31_of()
    d["feedback"]["L"] = {"poles": [0.5, 0.2]}
    meas = load_problem(write(tmp_path, d)).measurement
    p = load_problem(EX31_OF)
    eig = np.sort(np.linalg.eigvals(p.A - meas.L @ meas.C).real)
    np.testing.assert_allclose(eig, [0.2, 0.5], atol=1e-9)


def test_without_measurement_nothing_changes(tmp_path: Path) -> None:
    d = ex31_of()
    d.pop("measurement")
    assert load_problem(write(tmp_path, d)).measurement is None


BAD = [
    (lambda d: d["measurement"].update(C=[[1, 0, 0]]), "measurement.C", "expected 2 columns"),
    (lambda d: d["measurement"].update(C=[[0, 1]]), "measurement.C", "not detectable"),
    (lambda d: d["measurement"]["noise"].update(set={"box": {"lower": [0.05], "upper": [0.1]}}),
     "measurement.noise.set", "must contain 0"),
    (lambda d: d["measurement"]["noise"].update(set={"polytope": {"A": [[1], [-1]],
                                                                  "b": [0.1, -0.05]}}),
     "measurement.noise.set", "must contain 0"),
    (lambda d: d["measurement"]["noise"].update(set={"vertices": [[0.05], [0.1]]}),
     "measurement.noise.set", "must contain 0"),
    (lambda d: d["measurement"]["noise"].update(set={"box": {"lower": [-0.1, -0.1],
                                                             "upper": [0.1, 0.1]}}),
     "measurement.noise.set.box.lower", "expected 1 entries"),
    (lambda d: d["measurement"]["noise"].update(set={"box": {"lower": [-np.inf],
                                                             "upper": [0.1]}}),
     "measurement.noise.set.box.lower", "must be bounded"),
    (lambda d: d["measurement"]["noise"].update(input=[[1.0], [1.0]]),
     "measurement.noise.input", "expected 1 rows"),
    (lambda d: d["measurement"]["noise"].update(distribution={"type": "vertices"},
                                                set={"ball": {"norm": 2, "radius": 0.1}}),
     "measurement.noise.distribution.type", "polytopic measurement.noise.set"),
    (lambda d: d["measurement"].update(noise={"distribution": {"type": "uniform"}}),
     "measurement.noise.distribution.type", "needs measurement.noise.set"),
    (lambda d: d["feedback"].update(L=[[1.0, 0.0], [0.3, 0.0]]), "feedback.L",
     "expected 1 columns"),
    (lambda d: d["feedback"].update(L=[[3.0], [3.0]]), "feedback.L", "not Schur"),
    (lambda d: d["feedback"].update(L={"poles": [0.5, 1.2]}), "feedback.L.poles[1]",
     "unit disc"),
    (lambda d: d["feedback"].update(L={"poles": [0.5]}), "feedback.L.poles",
     "expected 2 entries"),
    (lambda d: d["feedback"].update(L={"poles": [0.5, 0.5]}), "feedback.L.poles",
     "cannot be placed"),
    (lambda d: (d.pop("measurement"), d["feedback"].update(L=[[1.0], [0.3]])), "feedback.L",
     "needs measurement"),
    (lambda d: (d["constraints"].update(input_rate={"box": {"lower": [-0.5], "upper": [0.5]}}),
                d["cost"].update(R_delta=1.0)), "measurement", "rate limit"),
]


@pytest.mark.parametrize(("edit", "field", "message"), BAD)
def test_bad_measurement_is_exit_2_naming_the_field(tmp_path: Path, capsys, edit,  # noqa: ANN001
                                                    field: str, message: str) -> None:
    d = copy.deepcopy(ex31_of())
    edit(d)
    spec = write(tmp_path, d)
    for cmd in ("validate", "design"):
        argv = [cmd, str(spec)] + (["-o", str(tmp_path / "o")] if cmd != "validate" else [])
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert field in err and message in err, err
        assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("method", ["smpc-mwps", "mwcc-dp"])
def test_methods_without_output_feedback_refuse(tmp_path: Path, capsys,  # noqa: ANN001
                                                method: str) -> None:
    d = ex31_of()
    d["controller"] = {"method": method}
    assert main(["validate", str(write(tmp_path, d))]) == 2
    err = capsys.readouterr().err
    assert "does not use measurement" in err and "estimation-error set E" in err, err
