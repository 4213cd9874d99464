"""What a result depends on, as one sha256: the key of resumable chunks.

:func:`fingerprint` hashes a value by content — arrays by dtype, shape and bytes,
dataclasses by their fields (never by cached attributes), mappings in key order — so the
normalized problem (matrices, sets, the loaded samples of a ``samples`` file, the CLI
overrides) and the design are identified by what they hold, not by the spec's bytes only.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

import umpc_cli


def _feed(h: Any, obj: Any) -> None:  # noqa: ANN401 - any value of a problem or design
    if obj is None or isinstance(obj, bool | str):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, int | np.integer):
        h.update(f"int:{int(obj)};".encode())
    elif isinstance(obj, float | np.floating):
        h.update(f"float:{float(obj).hex()};".encode())
    elif isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        h.update(f"array:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes() if a.dtype != object else repr(a.tolist()).encode())
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        h.update(f"dc:{type(obj).__qualname__}{{".encode())
        for f in dataclasses.fields(obj):
            h.update(f"{f.name}=".encode())
            _feed(h, getattr(obj, f.name))
        h.update(b"}")
    elif isinstance(obj, Mapping):
        h.update(b"map{")
        for k in sorted(obj, key=str):
            h.update(f"{k}=".encode())
            _feed(h, obj[k])
        h.update(b"}")
    elif isinstance(obj, list | tuple):
        h.update(f"seq{len(obj)}[".encode())
        for v in obj:
            _feed(h, v)
        h.update(b"]")
    else:  # an object of no known form: its type and public state
        h.update(f"obj:{type(obj).__qualname__}".encode())
        _feed(h, {k: v for k, v in vars(obj).items() if not k.startswith("_")}
              if hasattr(obj, "__dict__") else repr(obj))


def fingerprint(obj: Any) -> str:  # noqa: ANN401
    """sha256 (hex) of a value's content."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def design_identity(design: Any) -> str:  # noqa: ANN401 - a core Design
    """sha256 of what a controller is built from: gains, sets, tightenings, the policy."""
    return fingerprint({"method": design.method, "K": design.K, "P": design.P,
                        "K_f": design.K_f, "sets": design.sets,
                        "tightening": design.tightening,
                        "policy": design.data.get("policy")})


#: Problem fields that do not change a single number (the wall-clock budget of this call).
NOT_RESULTS = ("budget",)
#: Problem fields added later, left out while unset (``None``) so that the keys of runs
#: that do not use them stay what they were (a point x₀ has no ``initial_state`` law).
OPTIONAL_FIELDS = ("initial_state", "reference")


def problem_identity(problem: Any) -> str:  # noqa: ANN401 - a core Problem
    """sha256 of the normalized problem's content (the law of x₀ included), but
    :data:`NOT_RESULTS`."""
    return fingerprint({f.name: getattr(problem, f.name) for f in dataclasses.fields(problem)
                        if f.name not in NOT_RESULTS
                        and not (f.name in OPTIONAL_FIELDS and getattr(problem, f.name) is None)})


#: Problem fields a design never reads: the Monte Carlo sizes (``runs``, ``steps``) and the
#: time budget. A design reused across commands is keyed by everything else.
NOT_DESIGN_INPUTS = (*NOT_RESULTS, "runs", "steps")


def design_key(problem: Any) -> str:  # noqa: ANN401 - a core Problem
    """sha256 of what a method's design is computed from: the normalized problem's content
    (spec bytes, files it reads, method, options, x₀, seed, law of w) but
    :data:`NOT_DESIGN_INPUTS`, and the umpc version (another umpc may design otherwise)."""
    return fingerprint({"umpc_version": umpc_cli.__version__, "problem": {
        f.name: getattr(problem, f.name) for f in dataclasses.fields(problem)
        if f.name not in NOT_DESIGN_INPUTS
        and not (f.name in OPTIONAL_FIELDS and getattr(problem, f.name) is None)}})


def run_identity(command: str, problem: Any, design: Any, **settings: Any) -> dict[str, Any]:  # noqa: ANN401
    """The metadata a resumable run is keyed by: the normalized problem's content (which
    includes the content of every file the spec reads), the spec's bytes, the design, the
    run settings (method, seed, sizes, options) and the umpc version."""
    return {"command": command, "problem_sha256": problem_identity(problem),
            "spec_sha256": getattr(problem, "spec_sha256", ""),
            "design_sha256": design_identity(design), "method": problem.method,
            "umpc_version": umpc_cli.__version__,
            **{k: settings[k] for k in sorted(settings)}}


def key_of(meta: Mapping[str, Any]) -> str:
    """sha256 of a run's metadata (canonical JSON)."""
    return hashlib.sha256(json.dumps(meta, sort_keys=True, default=str).encode()).hexdigest()
