"""``--junit FILE`` on design, simulate and verify-mwps: JUnit XML, one test case per check,
failures where the check failed, written also when the command exits 1."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
CFG = ROOT / "configs" / "thesis"
EX31 = CFG / "ch3_ex1_double_integrator.yaml"
DCDC = CFG / "ch4_dcdc.yaml"
CH7 = CFG / "ch7_mwps_double_integrator.yaml"
BAD_K = ROOT / "tests" / "data" / "bad_design_specs" / "non_stabilizing_K.yaml"


def run(*args: object) -> int:
    return main([str(a) for a in args] + ["--quiet"])


def cases(path: Path) -> dict[str, str | None]:
    """{test case name: failure message or None}, after checking the counts add up."""
    root = ET.parse(path).getroot()
    suite = root.find("testsuite")
    out = {}
    for tc in suite.findall("testcase"):
        f = tc.find("failure")
        out[tc.get("name")] = None if f is None else f.get("message")
    assert int(suite.get("tests")) == len(out) == int(root.get("tests"))
    assert int(suite.get("failures")) == sum(v is not None for v in out.values())
    return out


def test_design_one_case_per_check(tmp_path: Path) -> None:
    assert run("design", EX31, "-o", tmp_path, "--junit", tmp_path / "r" / "design.xml") == 0
    checks = json.loads((tmp_path / "design.json").read_text())["checks"]
    got = cases(tmp_path / "r" / "design.xml")
    assert list(got) == [c["name"] for c in checks]
    assert all(v is None for v in got.values())


def test_design_refused_still_reports_the_failed_check(tmp_path: Path) -> None:
    assert run("design", BAD_K, "-o", tmp_path, "--junit", tmp_path / "d.xml") == 1
    assert not (tmp_path / "design.json").exists()
    got = cases(tmp_path / "d.xml")
    assert list(got) == ["A_K Schur (Assumption 3.2)"]
    assert "ρ = 1" in got["A_K Schur (Assumption 3.2)"]


def test_simulate_one_case_per_chance_constraint(tmp_path: Path) -> None:
    assert run("simulate", DCDC, "-o", tmp_path, "--runs", 200,
               "--junit", tmp_path / "s.xml") == 0
    doc = json.loads((tmp_path / "simulation.json").read_text())
    got = cases(tmp_path / "s.xml")
    groups = [k for k in doc["chance_constraints"] if k != "mission"]
    assert groups
    for g in groups:
        name = next(n for n in got if n.startswith(f"{g} constraints:"))
        met = doc["chance_constraints"][g]["met"]
        assert (got[name] is None) == met
    assert "online problem solved at every step" in got
    # one case per claim and per assumption of the verdict (design checks included),
    # failing exactly where the verdict does (issue 19)
    verdict = doc["verdict"]
    assert len(got) == len(verdict["cases"])
    assert len(got) == len(groups) + len(doc["closed_loop_checks"]) + 1 + sum(
        c["claim"].startswith("design check:") for c in verdict["cases"]) + (
        "disturbance_outside" in doc) + ("target" in doc["chance_constraints"]["mission"])
    assert {n for n, f in got.items() if f is not None} == {
        c["claim"] for c in verdict["cases"] if not c["ok"] and not c["note"]}


def test_certificate_case_fails_when_not_certified(tmp_path: Path) -> None:
    assert run("verify-mwps", CH7, "-o", tmp_path, "--missions", 100, "--threshold",
               "0.999", "--junit", tmp_path / "c.xml") == 1
    got = cases(tmp_path / "c.xml")  # the design checks it rests on, then the certificate
    ((name, failure),) = [(n, f) for n, f in got.items() if f is not None]
    assert name.startswith("MWPS ≥ 0.999") and failure.startswith("undecided")
    assert list(got)[-1] == name and all(n.startswith("design check:") for n in list(got)[:-1])
    assert run("verify-mwps", CH7, "-o", tmp_path / "ok", "--missions", 100, "--threshold",
               "0.9", "--junit", tmp_path / "ok.xml") == 0
    assert set(cases(tmp_path / "ok.xml").values()) == {None}


@pytest.mark.parametrize("command", ["design", "simulate", "verify-mwps"])
def test_junit_option_is_documented(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([command, "--help"]) == 0
    assert "--junit" in capsys.readouterr().out
