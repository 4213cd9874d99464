"""``--workers`` as the README writes it: no ``--quiet``, so the console and its progress
reporter are live; the run must still ship to the workers (it failed with exit 3, 'Could
not serialize object of type MissionChunks': the budget's reporter holds the console's
lock), and give the in-process certificate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.cli import run

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "configs" / "examples" / "mwps_double_integrator_x0_box.yaml"
VOLATILE = {"created", "timings_s", "workers"}


def _doc(path: Path) -> dict:
    doc = json.loads(path.read_text())
    for key in VOLATILE:
        doc.pop(key, None)
    return doc


def test_verify_mwps_on_two_workers_with_the_console_on(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["verify-mwps", BOX, "--missions", "4100"]
    code, _, err = run(capsys, *args, "-o", tmp_path / "w", "--workers", "2")
    assert code == 0, err[-2000:]
    assert "certified for x₀ ~ uniform on the box" in err
    code, _, err = run(capsys, *args, "-o", tmp_path / "p", "--quiet")
    assert code == 0, err
    assert _doc(tmp_path / "w" / "certificate.json") == _doc(tmp_path / "p" / "certificate.json")


def test_simulate_on_two_workers_with_the_console_on(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["simulate", BOX, "--runs", "2100", "--steps", "11"]
    code, _, err = run(capsys, *args, "-o", tmp_path / "w", "--workers", "2")
    assert code == 0, err[-2000:]
    code, _, err = run(capsys, *args, "-o", tmp_path / "p", "--quiet")
    assert code == 0, err
    ta = np.load(tmp_path / "w" / "trajectories.npz")
    tb = np.load(tmp_path / "p" / "trajectories.npz")
    for key in ("x", "u", "w", "status", "value"):
        assert np.array_equal(ta[key], tb[key], equal_nan=True), key
