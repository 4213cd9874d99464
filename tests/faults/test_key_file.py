"""The per-user key (umpc_cli.artifacts.keys) is created once and read whole: processes
starting side by side on a fresh machine (a CI matrix, pytest-xdist workers) all get the
same key, and none takes a key file half-written by another for 'no key'."""

from __future__ import annotations

import secrets
import threading
import time
from pathlib import Path

import pytest

from umpc_cli.artifacts import keys


def test_racing_first_uses_all_get_the_one_published_key(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "umpc" / "key"
    draw = secrets.token_bytes

    def slow_token_bytes(n: int) -> bytes:  # a creator that is slow to write its key
        time.sleep(0.05)
        return draw(n)

    monkeypatch.setattr(keys.secrets, "token_bytes", slow_token_bytes)
    start = threading.Barrier(8)
    got: list[bytes | None] = []

    def first_use() -> None:
        start.wait()
        got.append(keys._read_or_create(path))

    threads = [threading.Thread(target=first_use) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(got) == 8 and None not in got, got
    assert len(set(got)) == 1 and got[0] == path.read_bytes()
    assert path.stat().st_mode & 0o777 == 0o600
    assert [p.name for p in path.parent.iterdir()] == ["key"]  # no temporary file left


def test_a_key_file_others_can_read_is_not_trusted(tmp_path: Path) -> None:
    path = tmp_path / "key"
    path.write_bytes(b"k" * keys.KEY_BYTES)
    path.chmod(0o644)
    assert keys._read_or_create(path) is None
    path.chmod(0o600)
    assert keys._read_or_create(path) == b"k" * keys.KEY_BYTES
