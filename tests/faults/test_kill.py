"""SIGKILL at seeded moments of ``simulate`` and ``verify-mwps`` — while chunks are written,
between two file writes, in the middle of the final publish, or after a seeded delay —
then the same command again: the artifacts equal an uninterrupted run's (arrays bitwise,
JSON except timings), and in between no folder passes as complete with other numbers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.artifacts.publish import verify_folder
from umpc_cli.cli.app import main
from umpc_cli.errors import ArtifactError

from . import CH7, EX1, same_artifacts

COMMANDS = {
    "simulate": (["simulate", str(EX1), "--runs", "2500", "--steps", "6"],
                 ("simulation.json", "trajectories.npz")),
    "verify-mwps": (["verify-mwps", str(CH7), "--missions", "6000"], ("certificate.json",)),
}
# Named points (umpc_cli.artifacts.faults): every atomic write of a run (chunk files,
# staged artifacts, the manifest) between its fsync and its rename, after each chunk,
# once all files are staged, and between the renames of the publish.
POINTS = {
    "simulate": [*(f"tmp-written:{k}" for k in range(1, 8)), "chunk-saved:1", "chunk-saved:2",
                 "staged:1", "published-file:1", "published-file:2"],
    "verify-mwps": [*(f"tmp-written:{k}" for k in range(1, 7)), "chunk-saved:1",
                    "chunk-saved:2", "staged:1", "published-file:1"],
}
TIMED = 4  # per command: kills after a seeded delay


def _umpc(args: list[str], out: Path, env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "umpc_cli", *args, "-o", str(out), "--quiet"],
                            env={**os.environ, **(env or {})}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, float]]:
    """Uninterrupted runs (in a subprocess, as the killed ones) and their wall times."""
    refs = {}
    for name, (args, _) in COMMANDS.items():
        out = tmp_path_factory.mktemp(f"ref-{name}")
        t = time.perf_counter()
        p = _umpc(args, out)
        assert p.wait(timeout=120) == 0, p.stderr.read() if p.stderr else ""
        refs[name] = (out, time.perf_counter() - t)
    return refs


def _check_between(out: Path, ref: Path, files: tuple[str, ...]) -> None:
    """After the kill: the folder is refused, or what it vouches for is the full result."""
    if not out.exists():
        return
    try:
        sets = verify_folder(out)
    except ArtifactError:
        return
    if sets:
        same_artifacts(ref, out, *files)


def _resume_and_compare(args: list[str], out: Path, ref: Path, files: tuple[str, ...]) -> None:
    assert main([*args, "-o", str(out), "--quiet"]) == 0
    same_artifacts(ref, out, *files)
    assert sorted(p.name for p in out.iterdir() if p.name != ".designs") == sorted(
        ["manifest.json", *files])  # and the design kept for the next command


CASES = [(c, p) for c in COMMANDS for p in POINTS[c]]


@pytest.mark.parametrize(("command", "point"), CASES, ids=[f"{c}-{p}" for c, p in CASES])
def test_kill_at_a_named_point_then_resume(command: str, point: str, reference: dict,
                                           tmp_path: Path) -> None:
    args, files = COMMANDS[command]
    out = tmp_path / "out"
    p = _umpc(args, out, {"UMPC_FAULT_AT": point})
    assert p.wait(timeout=120) == -signal.SIGKILL, (point, p.stderr.read() if p.stderr else "")
    _check_between(out, reference[command][0], files)
    _resume_and_compare(args, out, reference[command][0], files)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_kill_after_seeded_delays_then_resume(command: str, reference: dict,
                                              tmp_path: Path) -> None:
    args, files = COMMANDS[command]
    ref, wall = reference[command]
    delays = np.random.default_rng(12).uniform(0.3, 1.1, TIMED) * wall
    for k, delay in enumerate(delays):
        out = tmp_path / f"out{k}"
        p = _umpc(args, out)
        try:
            p.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGKILL)
            p.wait()
        _check_between(out, ref, files)
        _resume_and_compare(args, out, ref, files)
