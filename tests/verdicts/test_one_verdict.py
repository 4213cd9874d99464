"""One verdict per command (issue 19, item 1): exit code, console, --json, JUnit, the
report's banner and its summary sentence all render the verdict computed once."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
# std 0.2 against the box |w_i| ≤ 0.1, declared a confidence region so the design passes:
# the runs leave W, some online problems become infeasible and the fallback breaks U
WIDE = ("distribution: {type: gaussian, mean: [0, 0], cov: [[0.04, 0], [0, 0.04]]}\n"
        "  set_probability: 0.5")


def _junit_failures(path: Path) -> set[str]:
    suite = ET.parse(path).getroot().find("testsuite")
    return {c.get("name") for c in suite.findall("testcase") if c.find("failure") is not None}


def _banner(html: str) -> tuple[str, str]:
    m = re.search(r'<div class="verdict (pass|fail)">([^<]*)</div>', html)
    assert m, "no verdict banner"
    return m.group(1), m.group(2)


def _run(tmp_path: Path, spec: Path, capsys, *extra: str) -> tuple[int, dict, str]:  # noqa: ANN001
    out = tmp_path / "out"
    code = main(["simulate", str(spec), "-o", str(out), "--runs", "100", "--junit",
                 str(tmp_path / "s.xml"), *extra])
    err = capsys.readouterr().err
    return code, json.loads((out / "simulation.json").read_text()), err


def test_an_infeasible_step_run_exits_1_and_every_output_says_so(tmp_path: Path,
                                                                  capsys) -> None:  # noqa: ANN001
    spec = tmp_path / "wide.yaml"
    spec.write_text(EX31.read_text().replace("distribution: {type: uniform}", WIDE))
    code, doc, err = _run(tmp_path, spec, capsys)
    assert code == 1
    v = doc["verdict"]
    assert not v["ok"]
    claims = {r["claim"] for r in v["reasons"]}
    assert "online problem solved at every step" in claims
    assert any(c.startswith("input constraints") for c in claims)  # the fallback broke U
    assert [n["claim"] for n in v["notes"]] == ["w ∈ W at every step (assumption of the "
                                                "guarantee)"]  # declared: noted, not counted
    assert "verdict: fail" in err
    assert _junit_failures(tmp_path / "s.xml") == claims
    assert main(["report", str(tmp_path / "out"), "--quiet"]) == 0
    html = (tmp_path / "out" / "report.html").read_text()
    assert _banner(html)[0] == "fail"
    assert "Verdict: negative" in html and "Closed-loop checks: all pass" not in html
    code, out, _ = main(["simulate", str(spec), "-o", str(tmp_path / "j"), "--runs", "100",
                         "--json"]), *capsys.readouterr()[:2]
    assert code == 1 and json.loads(out)["verdict"] == v


def test_a_good_run_passes_everywhere(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    code, doc, err = _run(tmp_path, EX31, capsys)
    assert code == 0 and doc["verdict"]["ok"] and doc["verdict"]["reasons"] == []
    assert "verdict: pass" in err
    assert _junit_failures(tmp_path / "s.xml") == set()
    assert main(["report", str(tmp_path / "out"), "--quiet"]) == 0
    assert _banner((tmp_path / "out" / "report.html").read_text())[0] == "pass"


def test_a_gaussian_law_outside_w_fails_simulate_and_a_request_is_noted(
        tmp_path: Path, capsys) -> None:  # noqa: ANN001
    spec = tmp_path / "g.yaml"
    spec.write_text(EX31.read_text().replace(
        "distribution: {type: uniform}",
        "distribution: {type: gaussian, mean: [0, 0], cov: [[0.0025, 0], [0, 0.0025]]}"))
    code, doc, _ = _run(tmp_path, spec, capsys)
    assert code == 1  # the design's ✗ (law not in W) and the runs outside W both count
    claims = [r["claim"] for r in doc["verdict"]["reasons"]]
    assert any(c.startswith("design check: disturbance law supported in W") for c in claims)
    assert "w ∈ W at every step (assumption of the guarantee)" in claims
    assert "outside the assumptions" in doc["verdict"]["reasons"][-1]["detail"]
    # asked for explicitly: the verdict says so, and does not count it
    code, doc, _ = _run(tmp_path, EX31, capsys, "--disturbance", "gaussian")
    notes = doc["verdict"]["notes"]
    assert notes and "as asked (--disturbance gaussian)" in notes[0]["detail"]
    assert code == (0 if doc["verdict"]["ok"] else 1)


@pytest.mark.parametrize("threshold, code", [("0.9", 0), ("0.999", 1)])
def test_the_certificate_verdict_is_the_exit_code(tmp_path: Path, threshold: str,
                                                  code: int) -> None:
    spec = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"
    assert main(["verify-mwps", str(spec), "-o", str(tmp_path), "--missions", "100",
                 "--threshold", threshold, "--quiet"]) == code
    doc = json.loads((tmp_path / "certificate.json").read_text())
    assert doc["verdict"]["ok"] == (code == 0) == doc["certified"]
