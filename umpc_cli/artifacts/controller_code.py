"""``umpc export --format c``: the explicit law as one dependency-free C99 pair,
``umpc_controller.h`` / ``umpc_controller.c`` (static tables, no allocation, double).

Numbers are written with ``repr`` (the shortest decimal that reads back to the same
double), so the C tables hold exactly the law of controller.json. The pair is written by
``umpc export`` as one artifact set with controller.json (staged, manifest last) and carries
the design's identity, which the source checks against its header when compiled.
"""

from __future__ import annotations

import re

import numpy as np
from jinja2 import Environment, PackageLoader, StrictUndefined

from umpc_cli import __version__
from umpc_cli.core.controllers.base import INPUT_ROUNDING
from umpc_cli.core.controllers.export import INSIDE_TOL, NEAREST_TOL, ExplicitLaw, ExportedQP


def _numbers(a: np.ndarray, per_line: int = 6) -> str:
    vals = [repr(float(v)) if np.isfinite(v) else ("INFINITY" if v > 0 else "-INFINITY")
            for v in np.asarray(a, dtype=float).ravel()]
    if not vals:
        return "0.0"
    lines = [", ".join(vals[i:i + per_line]) for i in range(0, len(vals), per_line)]
    return "    " + ",\n    ".join(lines)


def _ints(a: list[int]) -> str:
    return "    " + ", ".join(str(int(v)) for v in a)


def design_id(design_sha256: str) -> str:
    """``UMPC_DESIGN_ID`` (hex digits): the first 64 bits of design.json's sha256, which the
    C source compares with its header's at compile time (``#if ... #error``, C99)."""
    if not re.fullmatch(r"[0-9a-f]{64}", design_sha256):
        raise ValueError(f"design_sha256 must be 64 hex digits, got {design_sha256!r}")
    return design_sha256[:16]


def c_sources(qp: ExportedQP, law: ExplicitLaw, method: str, design_sha256: str,
              spec_name: str) -> dict[str, str]:
    """The text of ``umpc_controller.h`` and ``umpc_controller.c``."""
    env = Environment(loader=PackageLoader("umpc_cli.artifacts", "templates"),
                      undefined=StrictUndefined, keep_trailing_newline=True,
                      trim_blocks=True, lstrip_blocks=True)
    starts = np.concatenate([[0], np.cumsum([S.shape[0] for S in law.S])]).tolist()
    nz = 0 if qp.memory is None else qp.memory.M_d.shape[0]
    ctx = {
        "method": method, "version": __version__, "spec_name": spec_name,
        "design_sha256": design_sha256, "design_id": design_id(design_sha256),
        "parameter": qp.parameter[0] if len(qp.parameter) == 1 else f"({', '.join(qp.parameter)})",
        "definition": qp.definition, "fallback": qp.fallback, "count": law.count,
        "nx": qp.n_p - nz, "nu": qp.U.shape[0], "np": qp.n_p, "nz": nz,
        "inside_tol": repr(INSIDE_TOL), "nearest_tol": repr(NEAREST_TOL),
        "row_start": _ints(starts), "S": _numbers(np.vstack(law.S)),
        "s": _numbers(np.concatenate(law.s)), "D": _numbers(law.D), "e": _numbers(law.e),
        "fallback_V": _numbers(qp.fallback_V), "box": qp.input_box is not None,
    }
    if qp.input_box is not None:
        ctx.update(input_rounding=repr(INPUT_ROUNDING), u_lo=_numbers(qp.input_box[0]),
                   u_hi=_numbers(qp.input_box[1]))
    if nz:
        ctx.update(Dz=_numbers(law.Dz), ez=_numbers(law.ez),
                   fallback_Z=_numbers(qp.memory.fallback))
    return {name: env.get_template(f"{name}.j2").render(**ctx)
            for name in ("umpc_controller.h", "umpc_controller.c")}

