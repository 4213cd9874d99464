"""One writer per output folder: ``DIR/.umpc.lock``, held with ``flock`` while a command runs.

The kernel drops the lock when its holder dies, so a lock left by a killed run (its pid
no longer alive) is simply taken over. A second concurrent run into the same folder is
refused with exit 2 naming the holder's pid. Holding the lock, a run also removes what
killed runs left behind: temporary files and staging folders.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from umpc_cli.errors import ArtifactError, BadInputError

LOCK = ".umpc.lock"


def _holder(path: Path) -> str:
    try:
        info = json.loads(path.read_text())
        return f"pid {info['pid']}, since {info['since']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "pid unknown"


def clean_leftovers(folder: Path) -> list[Path]:
    """Remove temporary files and staging folders of earlier, killed runs (the caller
    holds the lock, so none of them is being written)."""
    gone = []
    chunks = [] if (folder / ".chunks").is_symlink() else folder.glob(".chunks/*/.*.tmp")
    designs = [] if (folder / ".designs").is_symlink() else folder.glob(".designs/.*.tmp")
    for p in [*folder.glob(".*.tmp"), *chunks, *designs, *folder.glob(".staging-*")]:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        gone.append(p)
    return gone


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold ``folder``'s lock for the block (creating the folder if needed).

    Raises
    ------
    BadInputError
        Another live umpc process holds the lock (the message names its pid).
    ArtifactError
        The folder or its lock file cannot be created.
    """
    folder = Path(folder)
    path = folder / LOCK
    try:
        folder.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)  # no symlink out
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise BadInputError(
                    f"output folder {folder} is in use by another umpc run ({_holder(path)}; "
                    f"lock file {path}); wait for it or choose another -o") from None
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the holder removed the file as we opened it: take the new one
    except OSError as exc:
        raise ArtifactError(f"cannot lock output folder {folder}: {exc.strerror or exc}"
                            ) from exc
    try:
        try:
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps({"pid": os.getpid(), "since": time.strftime(
                "%Y-%m-%dT%H:%M:%S")}).encode())
        except OSError:
            pass  # a full disk: the lock holds all the same, only its holder goes unnamed
        clean_leftovers(folder)
        yield folder
    finally:
        try:
            path.unlink(missing_ok=True)
        finally:
            os.close(fd)
