"""A failed check is exit 1: design checks the spec's x₀ (in 𝕏, online problem feasible)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]


def spec(tmp_path: Path, config: str, old: str, new: str) -> Path:
    src = ROOT / "configs" / "thesis" / config
    text = src.read_text(encoding="utf-8")
    assert old in text
    out = tmp_path / src.name
    out.write_text(text.replace(old, new), encoding="utf-8")
    return out


def design(capsys: pytest.CaptureFixture[str], path: Path, out: Path) -> tuple[int, str, dict]:
    code = main(["design", str(path), "-o", str(out)])
    err = capsys.readouterr().err
    doc = json.loads((out / "design.json").read_text())
    return code, err, {c["name"]: c for c in doc["checks"]}


def test_x0_outside_state_constraints_is_exit_1(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    p = spec(tmp_path, "ch3_ex1_double_integrator.yaml", "x0: [48.5, -8.4]", "x0: [48.5, 2.5]")
    code, err, checks = design(capsys, p, tmp_path / "o")
    assert code == 1 and "x₀ ∈ 𝕏" in err and "violated by 0.5" in err
    assert checks["x₀ ∈ 𝕏 (state constraints)"]["ok"] is False
    assert checks["x₀ ∈ 𝕏 (state constraints)"]["value"] == pytest.approx(-0.5)


def test_x0_on_the_boundary_passes_on_a_zero_margin(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    p = spec(tmp_path, "ch3_ex1_double_integrator.yaml", "x0: [48.5, -8.4]", "x0: [1.0, 2.0]")
    code, _, checks = design(capsys, p, tmp_path / "o")
    assert code == 0 and checks["x₀ ∈ 𝕏 (state constraints)"]["value"] == 0.0
    assert checks["online problem feasible at x₀"]["ok"] is True


def test_x0_where_the_online_problem_is_infeasible(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    p = spec(tmp_path, "ch3_ex1_double_integrator.yaml", "x0: [48.5, -8.4]", "x0: [99, -99]")
    code, err, checks = design(capsys, p, tmp_path / "o")
    assert code == 1 and "online problem feasible at x₀" in err
    assert checks["x₀ ∈ 𝕏 (state constraints)"]["ok"] is True
    assert checks["online problem feasible at x₀"]["ok"] is False


def test_smpc_ppi_failed_x0_check_is_exit_1(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    p = spec(tmp_path, "ch4_dcdc.yaml", "x0: [2.6, 3.2]", "x0: [40.0, 40.0]")
    code, err, checks = design(capsys, p, tmp_path / "o")
    assert code == 1 and "z_0 = x_0 ∈ 𝕏_N" in err
    assert checks["z_0 = x_0 ∈ 𝕏_N (Algorithm 1)"]["ok"] is False
    assert "x₀ ∈ 𝕏 (state constraints)" not in checks  # (4.24) constrains only t ≥ 1
