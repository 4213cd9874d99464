"""docs/ci.md: the GitHub Actions and GitLab CI examples run the same umpc commands, and
those commands work — run here line by line, as the pipelines would (issue #15)."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "ci.md"
SPEC = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"


def _blocks() -> list[dict]:
    return [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", DOC.read_text(),
                                                   flags=re.S)]


def _github(doc: dict) -> list[str]:
    steps = doc["jobs"]["umpc"]["steps"]
    return [s["run"] for s in steps if "run" in s and s["run"].startswith("umpc ")]


def _gitlab(doc: dict) -> list[str]:
    job = doc["umpc"]
    return [c for c in job["script"] + job.get("after_script", []) if c.startswith("umpc ")]


def test_both_examples_run_the_same_commands() -> None:
    github, gitlab = _blocks()
    assert _github(github) == _gitlab(gitlab)
    cmds = _github(github)
    for command in ("design", "simulate", "verify-mwps"):
        assert any(c.startswith(f"umpc {command} ") and "--junit" in c for c in cmds), command
    assert cmds[-1].startswith("umpc report ")
    assert gitlab["umpc"]["artifacts"]["reports"]["junit"] == "reports/*.xml"
    assert gitlab["umpc"]["artifacts"]["when"] == "always"
    uploads = [s for s in github["jobs"]["umpc"]["steps"] if "upload-artifact" in s.get("uses", "")]
    assert uploads and "report.html" in uploads[0]["with"]["path"]


@pytest.mark.slow
def test_the_pipeline_commands_work(tmp_path: Path) -> None:
    (tmp_path / "specs").mkdir()
    shutil.copy(SPEC, tmp_path / "specs" / "plant.yaml")
    env = {**os.environ, "COLUMNS": "120"}
    for line in _github(_blocks()[0]):
        argv = [sys.executable, "-m", "umpc_cli", *shlex.split(line)[1:]]
        res = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, env=env,
                             timeout=600)
        assert res.returncode == 0, f"{line}\n{res.stderr[-3000:]}"
    out = tmp_path / "umpc-out" / "plant"
    assert (out / "report.html").stat().st_size > 10_000
    counts = {}
    for name in ("design", "simulate", "certificate"):
        root = ET.parse(tmp_path / "reports" / f"{name}.xml").getroot()
        suite = root.find("testsuite")
        cases = suite.findall("testcase")
        assert int(suite.get("tests")) == len(cases) > 0
        assert int(suite.get("failures")) == sum(c.find("failure") is not None for c in cases)
        counts[name] = len(cases)
    import json

    design = json.loads((out / "design.json").read_text())
    assert counts["design"] == len(design["checks"])
    cert = json.loads((out / "certificate.json").read_text())
    assert counts["certificate"] == len(cert["verdict"]["cases"])  # design checks + MWPS
