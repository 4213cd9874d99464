"""The files a spec may read: only inside its own folder, unless ``--allow-outside-files``.

A spec from a pull request, run in CI, must not read the runner's files: a ``samples``
path must be relative, without ``..``, and resolve (symlinks followed) inside the spec's
folder. ``.npy`` headers are read first, so a header claiming 10¹¹ rows is refused before
any allocation, as are complex or non-numeric dtypes and FIFOs or devices.
"""

from __future__ import annotations

import contextvars
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

#: Set by ``--allow-outside-files`` for the command being run.
_allow_outside: contextvars.ContextVar[bool] = contextvars.ContextVar("allow_outside",
                                                                      default=False)
MAX_SAMPLES_BYTES = 1 << 30
"""Largest samples array read (1 GiB); larger is refused before it is loaded."""


@contextmanager
def allow_outside_files(allow: bool = True) -> Iterator[None]:
    """Let specs read files outside their folder within the block."""
    token = _allow_outside.set(allow)
    try:
        yield
    finally:
        _allow_outside.reset(token)


def outside_allowed() -> bool:
    return _allow_outside.get()


def contained(folder: Path, name: str) -> tuple[Path, str | None]:
    """``folder / name`` and, if the spec may not read it, why."""
    rel = Path(name)
    file = folder / rel
    if outside_allowed():
        return file, None
    hint = "; pass --allow-outside-files to let a spec read it"
    if rel.is_absolute() or ".." in rel.parts:
        return file, (f"'{name}' must be a path inside the spec's folder (no absolute path, "
                      f"no '..'){hint}")
    real = file.resolve()
    if not real.is_relative_to(folder.resolve()):
        return file, f"'{name}' is a symlink leading outside the spec's folder (to {real}){hint}"
    return file, None


def npy_problem(file: Path) -> str | None:
    """Why ``file`` cannot be a samples array, judged from its type and ``.npy`` header
    (``None`` if it can be loaded)."""
    try:
        st = file.stat()
    except FileNotFoundError:
        return "does not exist"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file (a FIFO, device or folder)"
    try:
        with open(file, "rb") as fh:
            version = np.lib.format.read_magic(fh)
            read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                    else np.lib.format.read_array_header_2_0)
            shape, _, dtype = read(fh)
            offset = fh.tell()
    except (OSError, ValueError, EOFError, SyntaxError) as exc:
        return f"is not a readable .npy array ({str(exc) or type(exc).__name__})"
    if dtype.kind == "c":
        return f"holds complex numbers ({dtype}); samples must be real"
    if dtype.kind not in "fiu":
        return f"holds {dtype} values; samples must be real numbers"
    need = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if need > MAX_SAMPLES_BYTES:
        return (f"header claims shape {shape} ({need / 2**30:.3g} GiB), above the samples "
                f"budget of {MAX_SAMPLES_BYTES / 2**30:.0f} GiB")
    if need > st.st_size - offset:
        return (f"header claims shape {shape} ({need} bytes) but the file holds only "
                f"{st.st_size - offset}: truncated or corrupt")
    return None
