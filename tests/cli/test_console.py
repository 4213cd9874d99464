"""What the console shows a person: K after design, an uncut compare table at 80 columns
with one common closed-loop cost, the solver fallbacks after simulate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from . import run

CFG = Path(__file__).resolve().parents[2] / "configs" / "thesis"
EX31 = CFG / "ch3_ex1_double_integrator.yaml"


def test_design_prints_the_gain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "design", EX31, "-o", tmp_path)
    assert code == 0
    K = json.loads((tmp_path / "design.json").read_text())["K"]
    line = next(ln for ln in err.splitlines() if ln.startswith("K = "))
    shown = np.array(json.loads(line[4:]))
    assert np.allclose(shown, K, rtol=1e-5)


def test_compare_table_fits_80_columns_and_has_a_common_cost(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    methods = ["tube-tvcs", "tube-chisci", "tube-rigid", "tube-mayne-langson"]
    code, _, err = run(capsys, "compare", EX31, "-o", tmp_path / "c", "--methods",
                       ",".join(methods), "--runs", "20")
    assert code == 1  # x₀ is outside the domains of the rigid tubes: refused (issue 19)
    rows = [ln for ln in err.splitlines() if ln.startswith(("┃", "│"))]
    assert not any("…" in ln for ln in rows)  # no cell cut (a slow stage's line may say …)
    assert max(len(ln) for ln in rows) <= 80
    for name in methods:
        assert any(ln.startswith(f"│ {name} ") for ln in err.splitlines()), name
    assert "common cost" in err and "the same for every method" in err
    assert "note — tube-mayne-langson" in err  # x₀ outside its domain, said below the table
    cost = json.loads((tmp_path / "c" / "comparison.json").read_text())["methods"][
        "tube-tvcs"]["closed_loop_cost"]
    # the same runs through `simulate` (same seed, same x₀): ℓ from its trajectories
    assert run(capsys, "simulate", EX31, "-o", tmp_path / "s", "--runs", "20")[0] == 0
    tr = np.load(tmp_path / "s" / "trajectories.npz")
    x, u = tr["x"][:, :-1], tr["u"]
    ell = np.einsum("rti,rti->rt", x, x) + 0.01 * np.einsum("rti,rti->rt", u, u)
    assert cost["per_step"] == pytest.approx(ell.mean(axis=0).tolist(), rel=1e-9)
    assert cost["mean"] == pytest.approx(ell.sum(axis=1).mean(), rel=1e-9)


def test_simulate_shows_fallbacks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "simulate", EX31, "-o", tmp_path, "--runs", "20")
    assert code == 0
    sol = json.loads((tmp_path / "simulation.json").read_text())["solver"]
    line = next(ln for ln in err.splitlines() if ln.startswith("online solves:"))
    assert f"fallbacks {sol['controller']['fallbacks']}" in line
    for k, v in sol["controller"]["fallback_by"].items():
        assert f"{k} {v}" in line
    assert "wall time [s]" in err
