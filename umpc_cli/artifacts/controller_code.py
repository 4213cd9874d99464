"""``umpc export --format c``: the controller as dependency-free C99,
``umpc_controller.h`` / ``umpc_controller.c`` (static tables, no allocation, double):
the explicit law (point location in its regions), or the implicit law (the condensed QP's
LDP and DAQP's dual active-set solver, whose MIT-licensed sources — ``daqp.c``,
``auxiliary.c``, ``factorization.c``, their headers and ``LICENSE-DAQP`` — are copied
beside them from this package's ``daqp`` folder).

Numbers are written with ``repr`` (the shortest decimal that reads back to the same
double), so the C tables hold exactly the law of controller.json. The files are written by
``umpc export`` as one artifact set with controller.json (staged, manifest last) and carry
the design's identity, which the source checks against its header when compiled.
"""

from __future__ import annotations

import re
from importlib import resources

import numpy as np
from jinja2 import Environment, PackageLoader, StrictUndefined

from umpc_cli import __version__
from umpc_cli.core.controllers.base import INPUT_ROUNDING
from umpc_cli.core.controllers.export import INSIDE_TOL, NEAREST_TOL, ExplicitLaw, ExportedQP
from umpc_cli.core.solvers.ldp import DenseLDP

DAQP_VERSION = "0.11.0"
"""The DAQP release whose C sources are shipped (``pip download daqp==0.11.0 --no-binary
:all:``, ``csrc/``): only the files the dual active-set loop ``daqp_ldp`` needs."""
DAQP_FILES = ("daqp.c", "auxiliary.c", "factorization.c", "daqp.h", "auxiliary.h",
              "factorization.h", "types.h", "constants.h")
DAQP_PRIMAL_TOL = 1e-6
"""DAQP's default ``primal_tol`` (constraint violation accepted, in G's units)."""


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


def _env() -> Environment:
    return Environment(loader=PackageLoader("umpc_cli.artifacts", "templates"),
                       undefined=StrictUndefined, keep_trailing_newline=True,
                       trim_blocks=True, lstrip_blocks=True)


def daqp_sources() -> dict[str, bytes]:
    """DAQP's C files and its licence (as ``LICENSE-DAQP``), as shipped."""
    folder = resources.files("umpc_cli.artifacts") / "daqp"
    out = {name: (folder / name).read_bytes() for name in DAQP_FILES}
    out["LICENSE-DAQP"] = (folder / "LICENSE").read_bytes()
    return out


def _estimator_context(qp: ExportedQP, ctx: dict) -> None:
    """The observer's tables (output feedback) in the template context."""
    est = qp.estimator
    ctx["estimator"] = est is not None
    if est is not None:
        ctx.update(ny=est.n_y, est_A=_numbers(est.A), est_B=_numbers(est.B),
                   est_C=_numbers(est.C), est_L=_numbers(est.L))


def implicit_sources(qp: ExportedQP, ldp: DenseLDP, max_iterations: int,
                     certificate: str, method: str, design_sha256: str,
                     spec_name: str, target: tuple[DenseLDP, int, str] | None = None
                     ) -> dict[str, str]:
    """The text of ``umpc_controller.h`` and ``umpc_controller.c`` of the implicit law;
    ``certificate`` says where ``UMPC_MAX_ITERATIONS`` comes from; ``target`` (tracking
    designs): the target QP's LDP, its iteration limit and where that comes from."""
    nz = 0 if qp.memory is None else qp.memory.M_d.shape[0]
    nt = 0 if qp.target is None else qp.target.n_t
    nd, nc, npar = ldp.n_d, ldp.n_c, qp.n_p
    state_doubles = 3 * nd + 6 * (nd + 1) + (nd + 1) * (nd + 2) // 2 + 3 * max(nc, 1) + nz
    ctx = {
        "method": method, "version": __version__, "spec_name": spec_name,
        "design_sha256": design_sha256, "design_id": design_id(design_sha256),
        "daqp_version": DAQP_VERSION,
        "parameter": qp.parameter[0] if len(qp.parameter) == 1 else f"({', '.join(qp.parameter)})",
        "definition": qp.definition, "fallback": qp.fallback,
        "nx": npar - nz - nt, "nu": qp.U.shape[0], "np": npar, "nz": nz, "nd": nd, "nc": nc,
        "ng": qp.G.shape[0], "nzr": int(ldp.zero_rows.size),
        "max_iterations": int(max_iterations), "certificate_comment": certificate,
        "state_bytes": 8 * state_doubles + 4 * (2 * nd + max(nc, 1)),
        "primal_tol": repr(DAQP_PRIMAL_TOL),
        "Rinv": _numbers(ldp.packed_Rinv()), "M": _numbers(ldp.M),
        "scaling": _numbers(ldp.scaling), "c0": _numbers(ldp.c0), "C_p": _numbers(ldp.C_p),
        "v0": _numbers(ldp.v0), "V_p": _numbers(ldp.V_p), "U": _numbers(qp.U),
        "V": _numbers(qp.V), "u0": _numbers(qp.u0), "fallback_V": _numbers(qp.fallback_V),
        "box": qp.input_box is not None, "plan": qp.plan is not None,
    }
    _estimator_context(qp, ctx)
    ctx["tracking"] = qp.target is not None
    ctx["r_rule"] = "r must be NULL (UMPC_NR = 0)"
    if qp.target is not None:
        if target is None:
            raise ValueError("a tracking design's C step needs its target QP's LDP")
        tl, limit, comment = target
        t = qp.target
        if np.any(tl.zero_g < 0):  # rows of Θ that are 0 (to rounding) hold: b_Θ > 0
            raise ValueError("the target QP has a zero row that fails")
        ctx.update(nr=t.n_r, nt=t.n_t, ntc=tl.n_c, nth=t.Theta_A.shape[0],
                   target_max_iterations=int(limit), target_comment=comment,
                   t_Rinv=_numbers(tl.packed_Rinv()),
                   t_M=_numbers(tl.M), t_scaling=_numbers(tl.scaling), t_c0=_numbers(tl.c0),
                   t_Cp=_numbers(tl.C_p), t_v0=_numbers(tl.v0), t_Vp=_numbers(tl.V_p),
                   Theta_A=_numbers(t.Theta_A), Theta_b=_numbers(t.Theta_b),
                   r_rule="r is the setpoint (UMPC_NR values, required); its target theta_r "
                          "is computed when r changes")
        ctx["state_bytes"] += 8 * (t.n_r + t.n_t * 7 + 6 + (t.n_t + 1) * (t.n_t + 2) // 2
                                   + 3 * tl.n_c) + 4 * (t.n_t + 1 + tl.n_c + 2)
    if ldp.zero_rows.size:
        ctx.update(zg=_numbers(qp.g[ldp.zero_rows]), zE=_numbers(qp.E[ldp.zero_rows]))
    if qp.input_box is not None:
        ctx.update(input_rounding=repr(INPUT_ROUNDING), u_lo=_numbers(qp.input_box[0]),
                   u_hi=_numbers(qp.input_box[1]))
    if nz:
        ctx.update(M_d=_numbers(qp.memory.M_d), M_p=_numbers(qp.memory.M_p),
                   fallback_Z=_numbers(qp.memory.fallback))
    if qp.plan is not None:
        pl = qp.plan
        ctx.update(PZd=_numbers(pl.Z_d), PZp=_numbers(pl.Z_p), Kf=_numbers(pl.K_f),
                   Akf=_numbers(pl.A_Kf), plan_nv=pl.K_f.shape[0])
    env = _env()
    return {name: env.get_template(tpl).render(**ctx) for name, tpl in (
        ("umpc_controller.h", "umpc_implicit.h.j2"),
        ("umpc_controller.c", "umpc_implicit.c.j2"))}


def c_sources(qp: ExportedQP, law: ExplicitLaw, method: str, design_sha256: str,
              spec_name: str) -> dict[str, str]:
    """The text of ``umpc_controller.h`` and ``umpc_controller.c`` (explicit law)."""
    env = _env()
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
    _estimator_context(qp, ctx)
    if qp.input_box is not None:
        ctx.update(input_rounding=repr(INPUT_ROUNDING), u_lo=_numbers(qp.input_box[0]),
                   u_hi=_numbers(qp.input_box[1]))
    if nz:
        ctx.update(Dz=_numbers(law.Dz), ez=_numbers(law.ez),
                   fallback_Z=_numbers(qp.memory.fallback))
    return {name: env.get_template(f"{name}.j2").render(**ctx)
            for name in ("umpc_controller.h", "umpc_controller.c")}

