"""``disturbance.input_c``: a continuous-time disturbance input Ec, sampled with the system
(issue 28.3). ZOH of ``[Ac Bc Ec]`` jointly, Euler ``E = dt Ec``; ``validate`` says which
form of E was used; ``input`` and ``input_c`` together, or ``input_c`` with a discrete
system, are refused (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import cont2discrete

from tests.spec.test_models import issues, variant, write
from umpc_cli.spec import load_problem, problem_summary

AC = [[0, 1, 0], [-2, -0.5, 1], [0, 0, -10]]
BC = [[0], [0], [10]]
EC = [[0, 0], [1, 0], [0, 5]]


def _ct(discretization: str = "zoh", **disturbance: object) -> dict:
    return variant(
        system={"Ac": AC, "Bc": BC, "dt": 0.05, "discretization": discretization},
        constraints={"state": {"box": {"lower": [-1] * 3, "upper": [1] * 3}},
                     "input": {"box": {"lower": [-5], "upper": [5]}}},
        disturbance={"set": {"box": {"lower": [-0.1, -0.1], "upper": [0.1, 0.1]}},
                     **disturbance},
        cost={"Q": {"eye": 3}, "R": 0.1})


def test_zoh_of_ec_is_the_joint_hold(tmp_path: Path) -> None:
    p = load_problem(write(tmp_path, _ct(input_c=EC)))
    A, B, C = np.array(AC, float), np.array(BC, float), np.array(EC, float)
    Ad, BEd, *_ = cont2discrete((A, np.hstack([B, C]), np.eye(3), np.zeros((3, 3))), 0.05)
    np.testing.assert_allclose(p.A, Ad, atol=1e-13)
    np.testing.assert_allclose(p.B, BEd[:, :1], atol=1e-13)
    np.testing.assert_allclose(p.E, BEd[:, 1:], atol=1e-13)
    # E = ∫₀^dt e^{Ac s} ds Ec, by the trapezoid rule on a fine grid
    s = np.linspace(0.0, 0.05, 2001)
    integral = np.trapezoid(np.stack([expm(A * t) for t in s]), s, axis=0)
    np.testing.assert_allclose(p.E, integral @ C, atol=1e-9)
    assert p.q == 2 and p.W.dim == 3  # w = E d: W = E D in ℝ³


def test_euler_of_ec(tmp_path: Path) -> None:
    p = load_problem(write(tmp_path, _ct("euler", input_c=EC)))
    np.testing.assert_allclose(p.E, 0.05 * np.array(EC, float))
    np.testing.assert_allclose(p.B, 0.05 * np.array(BC, float))


def test_validate_says_which_form(tmp_path: Path) -> None:
    rows = dict(problem_summary(load_problem(write(tmp_path, _ct(input_c=EC)))))
    assert rows["E from"].startswith("ZOH of disturbance.input_c (Ec)")
    assert "dt = 0.05 s" in rows["E from"]
    rows = dict(problem_summary(load_problem(write(tmp_path, _ct(input=EC)))))
    assert rows["E from"] == "disturbance.input, discrete time as given"
    out = subprocess.run([sys.executable, "-m", "umpc_cli", "validate", "--json",
                          str(write(tmp_path, _ct("euler", input_c=EC)))],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["summary"]["E from"].startswith(
        "Euler of disturbance.input_c (Ec) with the system")


def test_both_inputs_refused(tmp_path: Path) -> None:
    got = issues(tmp_path, _ct(input=EC, input_c=[list(r) for r in EC]))
    assert got == [("disturbance.input_c", "give disturbance.input (a discrete-time E) or "
                    "disturbance.input_c (a continuous-time Ec, sampled with the system), "
                    "not both")]
    out = subprocess.run([sys.executable, "-m", "umpc_cli", "validate",
                          str(write(tmp_path, _ct(input=EC, input_c=[list(r) for r in EC])))],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "not both" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.parametrize(("change", "message"), [
    ({"disturbance__input_c": [[1], [0]]}, "a continuous-time Ec needs a continuous-time "
     "system"),
])
def test_input_c_needs_a_continuous_system(tmp_path: Path, change: dict, message: str) -> None:
    data = variant(**change)
    data["disturbance"]["set"] = {"box": {"lower": [-0.1], "upper": [0.1]}}
    (path, msg), = issues(tmp_path, data)
    assert path == "disturbance.input_c" and msg.startswith(message)


def test_ec_shape_and_zero_column(tmp_path: Path) -> None:
    got = dict(issues(tmp_path, _ct(input_c=[[0, 0], [1, 0]])))
    assert got["disturbance.input_c"] == "expected 3 rows (Ec is n×q, n = 3), got 2"
    got = dict(issues(tmp_path, _ct(input_c=[[0, 0], [1, 0], [0, 0]])))
    assert got["disturbance.input_c"] == "column 1 of Ec is zero (d[1] would have no effect)"
