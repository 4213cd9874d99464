"""Artifact sets commit atomically; a folder mixing runs is refused naming the file; one
writer per folder; a full disk or a read-only folder leaves the previous set in place."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from umpc_cli.artifacts.publish import verify_folder
from umpc_cli.cli.app import main

from . import EX1

SIM = ["simulate", str(EX1), "--steps", "6", "--quiet"]


def _err(capsys: pytest.CaptureFixture[str]) -> str:
    return capsys.readouterr().err.replace("\n", " ")


def test_mixed_folder_is_refused_naming_the_file(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """trajectories.npz of one run beside simulation.json of another: exit 2."""
    a, b = tmp_path / "a", tmp_path / "b"
    assert main([*SIM, "--runs", "20", "-o", str(a)]) == 0
    assert main([*SIM, "--runs", "30", "-o", str(b)]) == 0
    assert main(["report", str(a), "--quiet"]) == 0
    shutil.copy(b / "trajectories.npz", a / "trajectories.npz")
    capsys.readouterr()
    assert main(["report", str(a)]) == 2
    err = _err(capsys)
    assert "trajectories.npz" in err and "does not match manifest.json" in err, err
    (a / "manifest.json").unlink()
    assert main(["report", str(a)]) == 2
    assert "not part of a complete artifact set" in _err(capsys)


def test_sets_from_different_specs_are_refused(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "other.yaml"
    other.write_text(EX1.read_text().replace("R: 0.01", "R: 0.02"))
    out = tmp_path / "out"
    assert main(["design", str(other), "-o", str(out), "--quiet"]) == 0
    assert main([*SIM, "--runs", "10", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 2
    assert "different specs" in _err(capsys)


def test_newer_umpc_artifacts_are_refused(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["design", str(EX1), "-o", str(out), "--quiet"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    m["umpc_version"] = "99.0.0"
    (out / "manifest.json").write_text(json.dumps(m))
    capsys.readouterr()
    assert main(["report", str(out)]) == 2
    assert "written by umpc 99.0.0, newer than this umpc" in _err(capsys)


def _holder(folder: Path) -> subprocess.Popen[str]:
    code = textwrap.dedent(f"""
        import sys, time
        from umpc_cli.artifacts.lock import folder_lock
        with folder_lock({str(folder)!r}):
            print("held", flush=True)
            time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline().strip() == "held"
    return p


def test_concurrent_run_is_refused_and_a_dead_holder_is_taken_over(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    holder = _holder(out)
    try:
        capsys.readouterr()
        assert main([*SIM, "--runs", "10", "-o", str(out)]) == 2
        err = _err(capsys)
        assert f"in use by another umpc run (pid {holder.pid}" in err, err
    finally:
        holder.kill()
        holder.wait()
    assert (out / ".umpc.lock").exists()  # left by the killed holder: stale
    (out / ".design.json.1234.tmp").write_text("left by a killed run")
    (out / ".staging-simulate-1-ab").mkdir()
    assert main([*SIM, "--runs", "10", "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        ".designs", "manifest.json", "simulation.json", "trajectories.npz"]


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 2 MiB tmpfs (needs root and mount(8); skipped otherwise)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs for the full-disk test: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill(folder: Path, leave: int) -> None:
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    with open(folder / "filler", "wb") as fh:
        fh.write(b"\0" * max(0, free - leave))


def test_full_disk_keeps_the_previous_set(small_disk: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = small_disk / "out"
    assert main([*SIM, "--runs", "40", "-o", str(out)]) == 0
    before = verify_folder(out)
    snapshot = {p.name: p.read_bytes() for p in out.iterdir() if p.name != ".designs"}
    _fill(small_disk, 64 * 1024)
    capsys.readouterr()
    assert main([*SIM, "--runs", "3000", "-o", str(out)]) == 2
    assert "No space left on device" in _err(capsys)
    (small_disk / "filler").unlink()
    assert verify_folder(out) == before
    left = {p.name for p in out.iterdir()} - {".chunks", ".designs"}
    assert left == set(snapshot) and all(
        (out / n).read_bytes() == b for n, b in snapshot.items())


def test_read_only_folder_is_bad_input(small_disk: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = small_disk / "out"
    assert main([*SIM, "--runs", "10", "-o", str(out)]) == 0
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    capsys.readouterr()
    assert main([*SIM, "--runs", "20", "-o", str(out)]) == 2
    err = _err(capsys)
    assert str(out) in err and "Read-only file system" in err, err
    assert main(["report", str(out), "--quiet"]) == 2  # report.html cannot be written
    verify_folder(out)
