"""Issue 23.2: an artifact folder names no file outside itself. A manifest entry naming
``../../etc/passwd`` or ``/dev/zero``, or an artifact that is a symlink to a device, a FIFO
or a file elsewhere, is refused in a second (exit 2, naming the file, never its content)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

from . import EX1

SECRET = "root:x:0:0:very-secret-line"


@pytest.fixture(scope="module")
def designed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("designed") / "d"
    assert main(["design", str(EX1), "-o", str(out), "--quiet"]) == 0
    return out


def _umpc(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "umpc_cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _add_to_manifest(folder: Path, name: str, digest: str) -> None:
    m = json.loads((folder / "manifest.json").read_text())
    m["sets"]["design"]["files"][name] = digest
    (folder / "manifest.json").write_text(json.dumps(m))


def test_manifest_entry_outside_the_folder_is_refused(designed: Path, tmp_path: Path) -> None:
    secret = tmp_path / "passwd"
    secret.write_text(SECRET + "\n")
    d = tmp_path / "a" / "b" / "d"
    shutil.copytree(designed, d)
    rel = os.path.relpath(secret, d)
    _add_to_manifest(d, rel, hashlib.sha256(secret.read_bytes()).hexdigest())
    r = _umpc("report", d)
    assert r.returncode == 2 and "manifest" in r.stderr, r.stderr
    assert SECRET not in r.stderr + r.stdout and rel not in r.stderr


def test_manifest_entry_naming_a_device_does_not_hang(designed: Path, tmp_path: Path) -> None:
    d = tmp_path / "d"
    shutil.copytree(designed, d)
    _add_to_manifest(d, "/dev/zero", "0" * 64)
    r = _umpc("report", d, timeout=30)
    assert r.returncode == 2 and "manifest" in r.stderr, r.stderr


@pytest.mark.parametrize("target", ["fifo", "/dev/zero", "secret"])
@pytest.mark.parametrize("command", ["report", "export"])
def test_an_artifact_symlink_is_refused(target: str, command: str, designed: Path,
                                        tmp_path: Path) -> None:
    d = tmp_path / "d"
    shutil.copytree(designed, d)
    if target == "fifo":
        dest = tmp_path / "pipe"
        os.mkfifo(dest)
    elif target == "secret":
        dest = tmp_path / "secret.json"
        dest.write_text(json.dumps({"kind": "design", "secret": SECRET}))
    else:
        dest = Path(target)
    (d / "design.json").unlink()
    os.symlink(dest, d / "design.json")
    r = _umpc(command, d, timeout=30)
    assert r.returncode == 2 and "design.json" in r.stderr, r.stderr
    assert SECRET not in r.stderr + r.stdout
