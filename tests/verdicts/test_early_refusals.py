"""Early and partial refusals (issue 19, item 5): a conflict that needs no computation fails
in validate/design before any work; compare runs every method it can and reports each
method's result or refusal (comparison.json ``status``/``reason``), exit 1 if any refused."""

from __future__ import annotations

import json
import time
from pathlib import Path

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
CH7 = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def test_steps_longer_than_the_mission_fail_in_validate(tmp_path: Path, capsys,  # noqa: ANN001
                                                        monkeypatch) -> None:  # noqa: ANN001
    import umpc_cli.pipeline.stages as pipeline

    def no_design(name: str) -> None:
        raise AssertionError("refused after the design started")

    monkeypatch.setattr(pipeline, "design_function", no_design)  # no module binds it by name
    spec = tmp_path / "long.yaml"
    spec.write_text(CH7.read_text().replace("steps: 11", "steps: 60"))
    for cmd in (["validate", str(spec)], ["design", str(spec), "-o", str(tmp_path / "o")]):
        t = time.process_time()
        assert main(cmd) == 2
        assert time.process_time() - t < 5.0  # CPU: parse and check only
        err = capsys.readouterr().err
        assert "simulation.steps" in err and "controller.mission.length = 11" in err
    t = time.process_time()
    assert main(["simulate", str(CH7), "--steps", "60", "-o", str(tmp_path / "o")]) == 2
    assert time.process_time() - t < 5.0  # CPU: before the design (it took 9 s, issue 19)
    assert "--steps = 60" in capsys.readouterr().err


def test_compare_reports_each_method_and_exits_1_on_a_refusal(tmp_path: Path) -> None:
    spec = tmp_path / "ex31.yaml"  # without mrpi_epsilon, which smpc-ppi would not use, and
    # with a slack mixed row, which smpc-ppi refuses in its design (ch. 4 has none)
    spec.write_text(EX31.read_text().replace("  mrpi_epsilon: 1.0e-4", "  # no epsilon")
                    .replace("  input: {box:", "  mixed: {C: [[1, 0]], D: [[1]], b: [1000]}\n"
                             "  input: {box:"))
    out = tmp_path / "out"
    assert main(["compare", str(spec), "--methods", "tube-tvcs,smpc-ppi,tube-rigid",
                 "--x0", "48,-7", "--runs", "20", "--steps", "10", "-o", str(out),
                 "--quiet"]) == 1
    doc = json.loads((out / "comparison.json").read_text())
    m = doc["methods"]
    assert list(m) == ["tube-tvcs", "smpc-ppi", "tube-rigid"]
    assert m["tube-tvcs"]["status"] == m["tube-rigid"]["status"] == "ok"
    assert m["tube-rigid"]["closed_loop_cost"]["mean"] > 0  # run despite the refusal
    assert m["smpc-ppi"]["status"] == "refused"
    assert m["smpc-ppi"]["reason"].startswith("constraints.mixed")
    # a field one method does not use refuses that method only
    assert main(["compare", str(EX31), "--methods", "tube-tvcs,smpc-ppi", "--x0", "48,-7",
                 "--runs", "20", "-o", str(out), "--quiet"]) == 1
    m = json.loads((out / "comparison.json").read_text())["methods"]
    assert m["tube-tvcs"]["status"] == "ok" and m["smpc-ppi"]["status"] == "refused"
    assert m["smpc-ppi"]["reason"].startswith("controller.mrpi_epsilon")
    # x₀ outside one method's domain
    assert main(["compare", str(spec), "--methods", "tube-tvcs,tube-rigid", "--x0", "52,-7.5",
                 "--runs", "20", "-o", str(out), "--quiet"]) in (0, 1)
    m = json.loads((out / "comparison.json").read_text())["methods"]
    assert all(e["status"] in ("ok", "refused") for e in m.values())
    assert main(["compare", str(spec), "--methods", "tube-tvcs,tube-rigid", "--x0", "48,-7",
                 "--runs", "20", "-o", str(out), "--quiet"]) == 0
