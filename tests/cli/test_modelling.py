"""Modelling fields through the CLI (issue #10): names/units/dt in artifacts and messages,
the cart examples with a force disturbance ``disturbance.input``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.errors import SpecError
from umpc_cli.spec import load_problem

from . import run

ROOT = Path(__file__).resolve().parents[2]
CART = ROOT / "configs" / "examples" / "cart3_force.yaml"
CART_SMPC = ROOT / "configs" / "examples" / "cart3_force_smpc.yaml"
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def test_defaults_without_names_or_units():
    p = load_problem(EX31)
    assert p.state_names == ("x1", "x2") and p.input_names == ("u1",)
    assert p.state_units == ("", "") and p.input_units == ("",)
    assert p.dt is None and p.state_label(0) == "x1"


def test_names_units_dt_of_the_cart():
    p = load_problem(CART)
    assert p.state_names == ("position", "velocity", "actuator force")
    assert p.input_names == ("force command",) and p.state_units == ("m", "m/s", "N")
    assert p.dt == 0.05 and p.state_label(1) == "velocity [m/s]"
    assert p.describe_state([0.6, 0, 0]) == ("position = 0.6 m, velocity = 0 m/s, "
                                             "actuator force = 0 N")


def test_duplicate_names_are_refused(tmp_path):
    text = CART.read_text().replace("[position, velocity, actuator force]",
                                    "[position, position, force]")
    f = tmp_path / "spec.yaml"
    f.write_text(text)
    where = r"names.states \(line \d+, col \d+\).*'position' appears 2"
    with pytest.raises(SpecError, match=where):
        load_problem(f)


def test_cart_designs_with_names_in_design_json(tmp_path, capsys):
    code, _, err = run(capsys, "design", CART, "-o", tmp_path, "--method", "tube-tvcs")
    assert code == 0, err
    doc = json.loads((tmp_path / "design.json").read_text())
    assert doc["names"] == {"states": ["position", "velocity", "actuator force"],
                            "inputs": ["force command"]}
    assert doc["units"] == {"states": ["m", "m/s", "N"], "inputs": ["N"]}
    assert doc["dt"] == 0.05
    assert np.allclose(doc["disturbance_input"]["E"], [[0.00123913], [0.04933904], [0]])
    assert "disturbance_set" not in doc  # W = E D is flat: the set given is d's
    assert all(c["ok"] for c in doc["checks"])
    assert "columns: states position, velocity, actuator force" in err


def test_cart_smpc_simulates_with_hard_inputs_and_labels(tmp_path, capsys):
    code, _, err = run(capsys, "simulate", CART_SMPC, "-o", tmp_path, "--runs", "20",
                       "--steps", "20")
    assert code == 0, err
    sim = json.loads((tmp_path / "simulation.json").read_text())
    assert sim["names"]["inputs"] == ["force command"] and sim["dt"] == 0.05
    assert sim["chance_constraints"]["input"]["risk"] == 0.0  # hard: no violation allowed
    assert sim["chance_constraints"]["state"]["risk"] == 0.1
    assert "input constraints: hard constraint" in err and "simulated time [s]" in err
    w = np.load(tmp_path / "trajectories.npz")["w"]
    assert w.shape == (20, 20, 3) and np.all(w[..., 2] == 0)  # w = E d, E[2] = 0
    np.testing.assert_allclose(w[..., 0] / w[..., 1], 0.00123913 / 0.04933904)


def test_x0_outside_names_the_states(tmp_path, capsys):
    text = CART.read_text().replace("x0: [0.6, 0, 0]", "x0: [0.99, 1.4, 0]")
    f = tmp_path / "spec.yaml"
    f.write_text(text)
    code, _, err = run(capsys, "simulate", f, "-o", tmp_path / "o", "--runs", "2",
                       "--steps", "2")
    assert code == 1
    assert "position = 0.99 m, velocity = 1.4 m/s" in err


def test_validate_prints_names_units_and_E(capsys):
    code, _, err = run(capsys, "validate", CART)
    assert code == 0
    assert "position [m], velocity [m/s], actuator force [N]" in err
    assert "dt = 0.05 s (20 Hz)" in err and "W = E D is 1-dimensional in ℝ^3" in err
