"""smpc-ppi from a new user's spec (issue 28.1): a truncated Gaussian or a uniform law has
its moments computed, ``moments`` draws from the Gaussian with those moments by default,
and every missing piece is named in one message."""

from __future__ import annotations

import copy
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.stats import truncnorm

from umpc_cli.core.distributions import Gaussian, Moments
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError, SpecError
from umpc_cli.spec import load_problem

design = design_function("smpc-ppi")
BOX = {"box": {"lower": [-0.02, -0.02], "upper": [0.02, 0.02]}}
MEAN, COV = [0.005, 0.005], {"eye": 2, "scale": 1.0e-4}
BASE = {
    "version": 1, "name": "new-user",
    "system": {"A": [[1, 0.0075], [-0.143, 0.996]], "B": [[4.798], [0.115]]},
    "constraints": {"state": {"box": {"lower": [-2, -3], "upper": [2, 3]}},
                    "input": {"box": {"lower": [-0.4], "upper": [0.4]}}},
    "disturbance": {"distribution": {"type": "gaussian", "mean": MEAN, "cov": COV}},
    "cost": {"Q": {"diag": [1, 10]}, "R": 1},
    "horizon": 10,
    "controller": {"method": "smpc-ppi"},
    "simulation": {"x0": [1, 1], "steps": 10, "runs": 50},
}


def spec(tmp_path: Path, **disturbance: object) -> Path:
    d = copy.deepcopy(BASE)
    if disturbance:
        d["disturbance"] = disturbance
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(d, sort_keys=False))
    return f


def test_truncated_gaussian_designs_with_its_exact_moments(tmp_path: Path) -> None:
    f = spec(tmp_path, set=BOX, distribution={"type": "truncated_gaussian", "mean": MEAN,
                                                "cov": COV})
    d = design(load_problem(f))
    assert d.ok
    a, b = (-0.02 - 0.005) / 0.01, (0.02 - 0.005) / 0.01
    m, v = truncnorm.stats(a, b, loc=0.005, scale=0.01, moments="mv")
    np.testing.assert_allclose(d.info["moments"]["mean"], [m, m], rtol=1e-12)
    np.testing.assert_allclose(d.info["moments"]["cov"], np.diag([v, v]), rtol=1e-12)
    check = next(c for c in d.checks if c.name.startswith("mean and covariance of w"))
    assert check.ok and "exact" in check.detail
    out = subprocess.run([sys.executable, "-m", "umpc_cli", "design", str(f), "-o",
                          str(tmp_path / "out"), "--quiet"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_uniform_on_a_polygon_designs(tmp_path: Path) -> None:
    tri = {"polytope": {"A": [[1, 0], [0, 1], [-1, -1]], "b": [0.02, 0.02, 0.02]}}
    d = design(load_problem(spec(tmp_path, set=tri, distribution={"type": "uniform"})))
    assert d.ok and d.info["moments"]["exact"]


def test_moments_default_to_the_gaussian_with_those_moments(tmp_path: Path) -> None:
    f = spec(tmp_path, distribution={"type": "moments", "mean": MEAN, "cov": COV})
    p = load_problem(f)
    assert isinstance(p.distribution, Moments) and isinstance(p.distribution.sample_as, Gaussian)
    np.testing.assert_array_equal(p.distribution.sample_as.mu, MEAN)
    np.testing.assert_array_equal(p.distribution.sample_as.sigma, np.eye(2) * 1e-4)


def test_moments_with_a_set_ask_for_sample_as(tmp_path: Path) -> None:
    with pytest.raises(SpecError) as e:
        load_problem(spec(tmp_path, set=BOX, distribution={"type": "moments", "mean": MEAN,
                                                             "cov": COV}))
    (issue,) = e.value.issues
    assert issue.path == "disturbance.distribution.sample_as"
    assert "truncated_gaussian" in issue.message and "drop the set" in issue.message


def test_gaussian_without_input_risk_says_what_to_give(tmp_path: Path) -> None:
    with pytest.raises(AssumptionError) as e:
        design(load_problem(spec(tmp_path)))
    msg = e.value.message
    assert "controller.chance.input_risk" in msg and "truncated_gaussian" in msg
    assert "unbounded support" in msg


def test_every_need_in_one_message(tmp_path: Path) -> None:
    d = copy.deepcopy(BASE)
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(d, sort_keys=False))
    out = subprocess.run([sys.executable, "-m", "umpc_cli", "design", str(f), "-o",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert out.returncode == 1 and out.stderr.count("smpc-ppi needs") == 1
    # mixed rows reach the design only through the Python problem (a spec is refused
    # earlier, exit 2 naming the field): one message names both needs
    mixed = (np.array([[1.0, 0.0]]), np.array([[1.0]]), np.array([1.0]))
    with pytest.raises(AssumptionError) as e:
        design(replace(load_problem(f), mixed=mixed))
    msg = e.value.message
    assert msg.startswith("smpc-ppi needs 2 more things: (1) ")
    assert "[constraints.mixed]" in msg and "[controller.chance.input_risk]" in msg
    d["constraints"]["mixed"] = {"C": [[1, 0]], "D": [[1]], "b": [1]}
    f.write_text(yaml.safe_dump(d, sort_keys=False))
    out = subprocess.run([sys.executable, "-m", "umpc_cli", "validate", str(f)],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "constraints.mixed" in out.stderr
