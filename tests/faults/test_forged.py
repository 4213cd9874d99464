"""Issue 23.1: chunks are authenticated under a key that is not in the folder. A forger who
recomputes a chunk's checksum (all a pull request can do) gets it recomputed, never merged,
and the certificate says how many of its missions were computed in this run."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

import umpc_cli.core.simulation.missions as missions
from umpc_cli.artifacts import keys

from . import chunk_files, rewrite_chunk, same_artifacts
from .test_chunks import MWPS, _interrupt, _partial, _resume


@pytest.fixture(autouse=True)
def _own_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test with its own key file (never the user's)."""
    monkeypatch.delenv(keys.KEY_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    keys._file_key.cache_clear()
    yield
    keys._file_key.cache_clear()


@pytest.fixture(scope="module")
def mwps_ref(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from umpc_cli.cli.app import main

    out = tmp_path_factory.mktemp("mwps-ref")
    assert main([*MWPS, "-o", str(out), "--quiet"]) == 0
    return out


def _flip(a: dict) -> None:
    """Consistent forged counts: every mission a success (or, were they all, none)."""
    n = int(a["missions"])
    s = n if int(a["successes"]) < n else 0
    a["successes"] = np.array(s, dtype=a["successes"].dtype)
    a["stage_safe"] = np.full_like(a["stage_safe"], max(s, int(a["stage_safe"].min())))


def test_forged_chunk_with_recomputed_checksum_is_recomputed(
        mwps_ref: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    files = _partial(monkeypatch, MWPS, out, missions, "run_chunk", 2)
    assert len(files) == 2
    for f in files:
        rewrite_chunk(f, _flip)  # checksum and shapes recomputed: the record is consistent
    calls, err = _resume(monkeypatch, capsys, MWPS, out, missions, "run_chunk")
    assert calls == [0, 1, 2]
    assert "recomputed 2 stored chunk" in err and "not authenticated" in err, err
    same_artifacts(mwps_ref, out, "certificate.json")
    cert = json.loads((out / "certificate.json").read_text())
    assert cert["provenance"] == {"missions_computed": 6000, "missions_resumed": 0,
                                  "chunks_rejected": 2}


def test_chunks_from_another_key_are_recomputed(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """Written on another machine (another key): recomputed; the same key resumes."""
    out = tmp_path / "run"
    monkeypatch.setenv(keys.KEY_ENV, "the CI secret")
    _partial(monkeypatch, MWPS, out, missions, "run_chunk", 2)
    monkeypatch.setenv(keys.KEY_ENV, "the CI secret")
    copy = tmp_path / "copy"
    import shutil

    shutil.copytree(out, copy)
    calls, err = _resume(monkeypatch, capsys, MWPS, out, missions, "run_chunk")
    assert calls == [2] and "recomputed" not in err
    cert = json.loads((out / "certificate.json").read_text())
    assert cert["provenance"] == {"missions_computed": 2000, "missions_resumed": 4000,
                                  "chunks_rejected": 0}
    monkeypatch.setenv(keys.KEY_ENV, "another machine")
    calls, err = _resume(monkeypatch, capsys, MWPS, copy, missions, "run_chunk")
    assert calls == [0, 1, 2] and "recomputed 2 stored chunk" in err, err


def test_the_per_user_key_is_private_and_stable(tmp_path: Path) -> None:
    path = keys.key_file()
    assert path == tmp_path / "cache" / "umpc" / "key" and not path.exists()
    tag = keys.mac(b"chunk")
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    keys._file_key.cache_clear()
    assert keys.mac(b"chunk") == tag and keys.verify(b"chunk", tag)
    assert not keys.verify(b"chunk!", tag) and not keys.verify(b"chunk", None)
    os.chmod(path, 0o644)  # readable by others: no longer trusted (a process-only key)
    keys._file_key.cache_clear()
    assert keys.mac(b"chunk") != tag


def test_no_chunk_is_trusted_without_a_mac(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    files = _partial(monkeypatch, MWPS, out, missions, "run_chunk", 1)
    rewrite_chunk(files[0], lambda a: None, record={"mac": None})
    _interrupt(monkeypatch, missions, "run_chunk", 99)
    calls, err = _resume(monkeypatch, capsys, MWPS, out, missions, "run_chunk")
    assert calls == [0, 1, 2] and "not authenticated" in err
    assert not chunk_files(out, "verify-mwps")
