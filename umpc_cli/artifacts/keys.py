"""The key that authenticates what umpc stores for its own later use (resumable chunks).

A chunk's own checksum proves nothing: whoever edits it can recompute it. So each chunk
record carries an HMAC-SHA256 under a key that is not in the output folder:

* ``UMPC_KEY`` (environment), when set and non-empty — for CI, a secret of the pipeline;
* otherwise a per-user key, 32 random bytes created on first use in
  ``$XDG_CACHE_HOME/umpc/key`` (default ``~/.cache/umpc/key``), mode 0600;
* if that file can be neither read nor created, a key for this process only (nothing
  stored before is then trusted: every chunk is recomputed, never a forged one merged).

A pull request can commit any file into a folder, but it cannot know this key, so every
chunk it forges, edits or copies from another machine fails the MAC and is recomputed.
The same key seals the spec path a design.json records (:func:`seal`): ``export`` reads a
spec outside the artifact folder only if this machine's umpc recorded it for that design.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import tempfile
from functools import cache
from pathlib import Path

KEY_ENV = "UMPC_KEY"
KEY_BYTES = 32


def key_file() -> Path:
    """Where the per-user key lives: ``$XDG_CACHE_HOME/umpc/key`` or ``~/.cache/umpc/key``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "umpc" / "key"


def _read(path: Path) -> bytes | None:
    """The key in ``path``: a regular file of this user's alone, of exactly the key's size."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode) or st.st_mode & 0o077:
            return None  # not ours alone: trust nothing it would vouch for
        key = fh.read(KEY_BYTES + 1)
    return key if len(key) == KEY_BYTES else None


def _create(path: Path) -> bytes:
    """A new key, published whole: written to a private temporary file, then hard-linked
    to ``path`` (the link fails if another process published first; its key is then read).
    A process starting beside the creator never reads a half-written key."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    key = secrets.token_bytes(KEY_BYTES)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".key-")  # mode 0600
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(key)
            fh.flush()
            os.fsync(fh.fileno())
        os.link(tmp, path)
    finally:
        os.unlink(tmp)
    return key


def _read_or_create(path: Path) -> bytes | None:
    """The stored key, created on first use; ``None`` if it can be neither read nor made."""
    for _ in range(2):
        try:
            return _read(path)
        except FileNotFoundError:
            pass
        except OSError:
            return None
        try:
            return _create(path)
        except FileExistsError:  # another process published its key meanwhile: read that
            continue
        except OSError:
            return None
    return None


@cache
def _file_key(path: str) -> bytes:
    key = _read_or_create(Path(path))
    return key if key is not None else secrets.token_bytes(KEY_BYTES)


def secret_key() -> bytes:
    """The MAC key: ``UMPC_KEY``, else the per-user key file (see the module docstring)."""
    env = os.environ.get(KEY_ENV)
    if env:
        return hashlib.sha256(b"umpc-key:" + env.encode("utf-8", "surrogateescape")).digest()
    return _file_key(str(key_file()))


def mac(data: bytes) -> str:
    """HMAC-SHA256 of ``data`` under :func:`secret_key` (hex)."""
    return hmac.new(secret_key(), data, hashlib.sha256).hexdigest()


def verify(data: bytes, tag: object) -> bool:
    """Whether ``tag`` is the MAC of ``data`` (constant-time comparison)."""
    return isinstance(tag, str) and hmac.compare_digest(mac(data), tag)


def seal(purpose: str, *fields: str) -> str:
    """MAC of a record of text fields, labelled by its purpose (a tag made for one use is
    never valid for another)."""
    return mac("\x00".join((purpose, *fields)).encode("utf-8", "surrogateescape"))


def check_seal(tag: object, purpose: str, *fields: str) -> bool:
    """Whether ``tag`` is :func:`seal` of ``purpose`` and ``fields`` (constant time)."""
    return isinstance(tag, str) and hmac.compare_digest(seal(purpose, *fields), tag)


SPEC_FILE = "design.spec_file"
"""The purpose of the seal over (design.json's sha256, its ``spec_file``, ``spec_sha256``),
kept as ``spec_file_mac`` in the design set's manifest entry."""
