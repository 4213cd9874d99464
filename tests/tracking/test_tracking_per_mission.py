"""A fixed setpoint per mission (issue 20): smpc-mwps and mwcc-dp compute the target once,
measure the cost from it and keep the mission's safe event; a schedule is refused."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.cli.app import main
from umpc_cli.core.problem import Reference
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
TOY = ROOT / "configs" / "thesis" / "ch6_toy.yaml"
MWPS = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"


def _toy(tmp_path: Path, extra: str) -> Path:
    p = tmp_path / "toy.yaml"
    p.write_text(TOY.read_text().replace("states: 1101, inputs: 21", "states: 301, inputs: 11")
                 .replace("  P: 1 ", f"  P: 1\n{extra}  #"))
    return p


def test_mwcc_dp_reference_is_its_stage_cost_target(tmp_path: Path) -> None:
    """reference r = 0.5 on the scalar toy (steady input 0) gives the policy of
    cost.x_ref = [0.5], and not the regulator's."""
    ref = make_design(replace(load_problem(_toy(tmp_path, "")),
                              reference=Reference(np.array([0.5]), (0,))))
    xref = make_design(load_problem(_toy(tmp_path, "  x_ref: [0.5]\n")))
    reg = make_design(load_problem(_toy(tmp_path, "")))
    a, b, c = (d.info["dp"]["tables"]["lp"] for d in (ref, xref, reg))
    keys = [k for k in a if isinstance(a[k], np.ndarray | list)]
    assert keys and all(np.array_equal(np.asarray(a[k]), np.asarray(b[k])) for k in keys)
    assert not all(np.array_equal(np.asarray(a[k]), np.asarray(c[k])) for k in keys)
    assert "fixed for the mission" in ref.info["mwps_guarantee"]["statement"]


def test_mwps_mission_moves_to_the_target_and_keeps_its_safe_event() -> None:
    """ch. 7 double integrator from x0 = (−8, 0), r = −5 on the position: the mission ends
    near −5 (regulation ends near 0); the sample sizes and the guarantee are unchanged."""
    p = load_problem(MWPS)
    reg = make_design(p)
    trk = make_design(replace(p, reference=Reference(np.array([-5.0]), (0,))))
    assert np.array_equal(reg.tightening["N_k_at_S0"], trk.tightening["N_k_at_S0"])
    assert trk.info["S"] == reg.info["S"]
    runs = 40
    end_trk = run_closed_loop(trk, np.array([-8.0, 0.0]), steps=11, runs=runs, seed=0).x[:, -1, 0]
    end_reg = run_closed_loop(reg, np.array([-8.0, 0.0]), steps=11, runs=runs, seed=0).x[:, -1, 0]
    assert abs(end_trk.mean() + 5.0) < 0.5 and abs(end_reg.mean()) < 1.5, (end_trk.mean(),
                                                                          end_reg.mean())


@pytest.mark.parametrize("method", ["smpc-mwps", "mwcc-dp"])
def test_a_schedule_is_refused_per_mission(tmp_path: Path, capsys, method: str) -> None:  # noqa: ANN001
    spec = MWPS if method == "smpc-mwps" else _toy(tmp_path, "")
    text = spec.read_text() + "reference: {r: [0.5], outputs: [0]}\n"
    s = tmp_path / "s.yaml"
    s.write_text(text.replace("  seed: 0\n", "  seed: 0\n  reference: [{step: 0, r: [0.5]}, "
                              "{step: 1, r: [0.2]}]\n"))
    assert main(["validate", str(s)]) == 2
    err = capsys.readouterr().err
    assert "simulation.reference" in err and "fixed setpoint per mission" in err, err
    s.write_text(text)
    assert main(["validate", str(s)]) == 0, capsys.readouterr().err
    out = tmp_path / "o"
    assert main(["simulate", str(s), "-o", str(out), "--runs", "2",
                 "--reference", "0:0.5;1:0.2"]) == 2
    err = capsys.readouterr().err
    assert "--reference" in err and "2 pieces" in err and "Traceback" not in err, err


def test_mwcc_dp_refuses_both_x_ref_and_reference(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    s = _toy(tmp_path, "  x_ref: [0.5]\n")
    s.write_text(s.read_text() + "reference: {r: [0.5], outputs: [0]}\n")
    assert main(["validate", str(s)]) == 2
    assert "cost.x_ref" in capsys.readouterr().err
