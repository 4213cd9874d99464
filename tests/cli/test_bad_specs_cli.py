"""The bad-spec corpora through the CLI: spec errors (``tests/data/bad_specs``, exit 2) and
design-level refusals (``tests/data/bad_design_specs``, exit 1 or 3). Each must print a
clear message naming the cause, no traceback, and write nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from . import run

DATA = Path(__file__).resolve().parents[1] / "data"
BAD_SPECS = DATA / "bad_specs"
BAD_DESIGNS = DATA / "bad_design_specs"


def corpus(folder: Path) -> dict[str, dict]:
    expected = yaml.safe_load((folder / "expected.yaml").read_text(encoding="utf-8"))
    files = sorted(p.name for p in folder.glob("*.yaml") if p.name != "expected.yaml")
    assert sorted(expected) == files, "every corpus file needs an entry in expected.yaml"
    return expected


SPEC_CASES = corpus(BAD_SPECS)
DESIGN_CASES = corpus(BAD_DESIGNS)


@pytest.mark.parametrize("name", sorted(SPEC_CASES))
@pytest.mark.parametrize("command", ["validate", "design"])
def test_bad_spec(name: str, command: str, tmp_path: Path,
                  capsys: pytest.CaptureFixture[str]) -> None:
    case = SPEC_CASES[name]
    out_dir = tmp_path / "out"
    argv = [command, BAD_SPECS / name] + (["-o", out_dir] if command == "design" else [])
    code, out, err = run(capsys, *argv)
    assert code == case["exit"]
    for fragment in case["contains"]:
        assert fragment in err, f"{fragment!r} not in {err!r}"
    assert "Traceback" not in err
    assert out == ""
    assert not out_dir.exists() or not any(out_dir.iterdir())


@pytest.mark.parametrize("name", sorted(SPEC_CASES))
def test_bad_spec_json_error(name: str, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    """With --json the failure is one JSON object on stdout carrying the same message."""
    case = SPEC_CASES[name]
    code, out, _ = run(capsys, "design", BAD_SPECS / name, "-o", tmp_path / "o", "--json")
    assert code == case["exit"]
    doc = json.loads(out)
    assert doc["exit_code"] == case["exit"]
    for fragment in case["contains"]:
        assert fragment in doc["error"]["message"]


@pytest.mark.parametrize("name", sorted(DESIGN_CASES))
def test_bad_design_spec_is_a_valid_spec(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "validate", BAD_DESIGNS / name)
    assert code == 0, err


@pytest.mark.parametrize("name", sorted(DESIGN_CASES))
def test_bad_design_spec(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    case = DESIGN_CASES[name]
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "design", BAD_DESIGNS / name, "-o", out_dir)
    assert code == case["exit"]
    for fragment in case["contains"]:
        assert fragment in err, f"{fragment!r} not in {err!r}"
    assert "Traceback" not in err and out == ""
    assert not (out_dir / "design.json").exists()


@pytest.mark.parametrize("name", sorted(n for n, c in DESIGN_CASES.items() if "field" in c))
def test_bad_design_spec_names_the_field(name: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """The message names the spec field the failed assumption is about (JSON error)."""
    case = DESIGN_CASES[name]
    code, out, _ = run(capsys, "design", BAD_DESIGNS / name, "-o", tmp_path, "--json")
    assert code == case["exit"]
    assert f"[{case['field']}]" in json.loads(out)["error"]["message"]


@pytest.mark.parametrize("name", sorted(n for n, c in DESIGN_CASES.items() if "field" in c))
def test_bad_design_spec_field_is_printed(name: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """The human-readable line keeps '[field]' (rich markup is escaped)."""
    case = DESIGN_CASES[name]
    code, _, err = run(capsys, "design", BAD_DESIGNS / name, "-o", tmp_path)
    assert code == case["exit"]
    assert f"[{case['field']}]" in err


def test_spec_error_pattern_is_printed_verbatim(capsys: pytest.CaptureFixture[str]) -> None:
    """A regex with brackets in a spec error is printed as written, not as rich markup."""
    code, _, err = run(capsys, "validate", BAD_SPECS / "three_problems.yaml")
    assert code == 2
    assert "must match ^[a-z0-9_-][a-z0-9._-]*$" in err
