"""Mixed/output constraints (``constraints.mixed``: C x + D u ≤ b) are counted in closed
loop like states and inputs: per-step rates with intervals, ``max_excess``, a hard
constraint verdict, mission success, the report and JUnit (issue 19, item 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from umpc_cli.cli.app import main
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.simulation.summary import summarize
from umpc_cli.pipeline.stages import make_design
from umpc_cli.report.documents import simulation_document
from umpc_cli.report.junit import simulation_cases
from umpc_cli.spec import load_problem

EX31 = Path(__file__).resolve().parents[2] / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
MIXED = "  mixed: {C: [[0, 1]], D: [[0.5]], b: [1.3]}\n"  # y = x₂ + u/2 ≤ 1.3


def _spec(tmp_path: Path, extra: str = MIXED) -> Path:
    text = EX31.read_text().replace("  input: {box: {lower: [-1], upper: [1]}}\n",
                                    "  input: {box: {lower: [-1], upper: [1]}}\n" + extra)
    spec = tmp_path / "ex31_mixed.yaml"
    spec.write_text(text)
    return spec


def test_a_mixed_overshoot_of_1e_4_is_counted(tmp_path: Path) -> None:
    design = make_design(load_problem(_spec(tmp_path), runs=20, steps=5))
    res = run_closed_loop(design, np.array([48.5, -8.4]), steps=5, runs=20, seed=0)
    # run 3 at step 2: y = x₂ + u/2 = 1.3001, 1e-4 past its bound; nothing else changes
    x, u = res.x.copy(), res.u.copy()
    u[3, 2, 0] = 2 * (1.3 + 1e-4 - x[3, 2, 1])
    bad = type(res)(x, u, res.w, res.z, res.status, res.value, res.solve_time_s, 0)
    s = summarize(design, bad, seed=0, x0=np.array([48.5, -8.4]))
    assert s.mixed_violation_rate.tolist() == [0, 0, 1 / 20, 0, 0]
    assert abs(s.max_excess["mixed"] - 1e-4) < 1e-9
    assert s.chance["mixed"]["risk"] == 0.0 and not s.chance["mixed"]["met"]
    assert s.chance["mixed"]["failed_steps"] == [2]
    assert s.mission_success_rate == 19 / 20
    doc = simulation_document(design, s, {"total": 0.0})
    assert doc["mixed_violation_rate"][2] == 0.05
    cases = {c.name: c for c in simulation_cases(doc)}
    mixed = [c for n, c in cases.items() if n.startswith("mixed constraints")]
    assert len(mixed) == 1 and not mixed[0].ok
    ok = summarize(design, res, seed=0, x0=np.array([48.5, -8.4]))
    assert ok.chance["mixed"]["met"] and ok.max_excess["mixed"] == 0.0


def test_simulation_json_has_a_mixed_group(tmp_path: Path) -> None:
    out = tmp_path / "out"
    junit = tmp_path / "sim.xml"
    assert main(["simulate", str(_spec(tmp_path)), "--runs", "50", "--steps", "8",
                 "-o", str(out), "--junit", str(junit), "--quiet"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    assert len(doc["mixed_violation_rate"]) == 8
    assert set(doc["mixed_violation_interval"]) == {"lower", "upper"}
    assert doc["chance_constraints"]["mixed"]["met"] is True
    assert doc["max_excess"]["mixed"] == 0.0
    names = junit.read_text()
    assert "mixed constraints: no violation in any run" in names
    assert "state constraints: no violation in any run" in names
    assert "input constraints: no violation in any run" in names
    assert main(["report", str(out), "--quiet"]) == 0
    assert "mixed rate" in (out / "report.html").read_text()
