"""The spec layer: the only place that reads user input (YAML) and turns it into a
:class:`umpc_cli.core.problem.Problem`.

``load_spec`` parses and validates (strict YAML, models, then semantic checks) and reports
every problem at once as one :class:`~umpc_cli.errors.SpecError`.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from umpc_cli.core.distributions import (
    Distribution,
    Empirical,
    Gaussian,
    Moments,
    TruncatedGaussian,
    UniformOnSet,
    VerticesOf,
)
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import BadInputError, SpecError, SpecIssue
from umpc_cli.spec.keys import keys_at
from umpc_cli.spec.matrices import describe
from umpc_cli.spec.models import Spec
from umpc_cli.spec.semantic import check_spec, raw_shape_issues
from umpc_cli.spec.to_problem import load_problem
from umpc_cli.spec.yaml_io import YamlDocument, join_path, parse_yaml, read_text

__all__ = [
    "DigestMismatch",
    "LoadedSpec",
    "describe_law",
    "Spec",
    "load_document",
    "load_problem",
    "load_spec",
    "problem_summary",
    "spec_json_schema",
    "validate_document",
]


@dataclass(frozen=True)
class LoadedSpec:
    """A validated spec with what the conversion to a problem needs: node positions, the
    folder relative paths refer to, and the sha256 of the file bytes."""

    spec: Spec
    doc: YamlDocument
    folder: Path
    sha256: str
    source: str

    def issue(self, path: str, message: str) -> SpecIssue:
        """A :class:`SpecIssue` at ``path`` (or its nearest ancestor's position)."""
        line, col = self.doc.position(path)
        return SpecIssue(path, message, line, col)


class DigestMismatch(BadInputError):
    """A spec file whose bytes are not the ones expected (checked before they are parsed,
    so that nothing of a file named by an artifact is ever echoed in a spec error)."""


def load_document(path: str | Path, expect_sha256: str | None = None,
                  method: str | None = None, how: str = "", *,
                  defer_method: bool = False) -> LoadedSpec:
    """Read, parse and validate a spec file (see :func:`load_spec`); with
    ``expect_sha256``, bytes of another sha256 are refused unparsed (:class:`DigestMismatch`);
    ``method`` (named by ``how``, e.g. ``" (--method)"``) is the method that will run, whose
    unused fields are refused (:func:`~umpc_cli.spec.semantic.check_spec`); with
    ``defer_method`` those checks are left to the caller
    (:func:`~umpc_cli.spec.semantic.method_issues`).
    """
    text, raw = read_text(path)
    if expect_sha256 is not None and hashlib.sha256(raw).hexdigest() != expect_sha256:
        raise DigestMismatch(f"spec '{path}': its sha256 is not the expected "
                             f"{expect_sha256[:12]}… (the file was not parsed)")
    source = f"spec '{path}'"
    doc = parse_yaml(text, source)
    spec = validate_document(doc, source, method, how, defer_method=defer_method)
    return LoadedSpec(
        spec, doc, Path(path).resolve().parent, hashlib.sha256(raw).hexdigest(), source
    )


def load_spec(path: str | Path) -> Spec:
    """The validated :class:`Spec` of a YAML file.

    Raises
    ------
    BadInputError
        The file is missing, a directory, unreadable, too large or not UTF-8.
    SpecError
        Invalid YAML or an invalid spec: every issue, each with its path, line and column.
    """
    return load_document(path).spec


def validate_document(doc: YamlDocument, source: str = "spec", method: str | None = None,
                      how: str = "", *, defer_method: bool = False) -> Spec:
    """Models first; if they pass, the semantic checks (for ``method`` when given, else the
    spec's own; none of the method's own with ``defer_method``). One :class:`SpecError`
    with all issues."""
    if not isinstance(doc.data, dict):
        line, col = doc.position("")
        raise SpecError([SpecIssue("", "a spec must be a mapping of sections", line, col)], source)
    nul = [SpecIssue(p, "a NUL character (\\0) is not allowed in a name or string",
                     *doc.position(p)) for p in _nul_paths(doc.data, "")]
    if nul:
        raise SpecError(nul, source)
    try:
        spec = Spec.model_validate(doc.data)
    except ValidationError as e:
        issues = _merge_union_issues([_issue_of(err, doc) for err in e.errors()])
        seen = {i.path for i in issues}
        issues += [SpecIssue(p, msg, *doc.position(p)) for p, msg in raw_shape_issues(doc.data)
                   if p not in seen]
        raise SpecError(issues, source) from None
    issues = [SpecIssue(p, msg, *doc.position(p))
              for p, msg in check_spec(spec, method, how, defer_method=defer_method)]
    if issues:
        raise SpecError(issues, source)
    return spec


def _nul_paths(data: Any, path: str) -> list[str]:  # noqa: ANN401
    """Paths of every key or string holding a NUL character (they reach file names, the
    console and report.html; refused everywhere)."""
    if isinstance(data, str):
        return [path] if "\0" in data else []
    out: list[str] = []
    if isinstance(data, dict):
        for k, v in data.items():
            child = join_path(path, str(k))
            out += [child] if "\0" in str(k) else _nul_paths(v, child)
    elif isinstance(data, list | tuple):
        for i, v in enumerate(data):
            out += _nul_paths(v, join_path(path, i))
    return out


# --- pydantic errors → issues ------------------------------------------------------------


def _path_of(loc: tuple[Any, ...], data: Any, keep_last: bool) -> str:  # noqa: ANN401
    """Field path of a pydantic ``loc``; components that are union tags (absent from the
    data) are skipped."""
    path, cur = "", data
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(cur, dict) and isinstance(part, str) and part in cur:
            path, cur = join_path(path, part), cur[part]
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            path, cur = join_path(path, part), cur[part]
        elif last and keep_last and isinstance(part, str | int):
            path = join_path(path, part)
    return path


_TYPE_WORDS = {
    "int_type": "an integer",
    "int_from_float": "an integer",
    "float_type": "a number",
    "string_type": "a string",
    "bool_type": "true or false",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "list_type": "a list",
}


def _suggest(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.7)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _message(err: dict[str, Any]) -> str:
    kind, value, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    if kind == "extra_forbidden":
        key = str(err["loc"][-1])  # suggest only keys valid at this place
        return f"unknown key '{key}'{_suggest(key, keys_at(tuple(err['loc'])))}"
    if kind == "missing":
        return "required key is missing"
    if kind in _TYPE_WORDS:
        return f"expected {_TYPE_WORDS[kind]}, got {describe(value)}"
    if kind == "literal_error":
        expected = re.split(r", | or ", str(ctx.get("expected", "")))
        options = [o.strip().strip("'") for o in expected]
        hint = _suggest(value, options) if isinstance(value, str) else ""
        return f"expected one of {', '.join(options)}; got {describe(value)}{hint}"
    if kind == "union_tag_invalid":
        tags = [t.strip().strip("'") for t in str(ctx.get("expected_tags", "")).split(",")]
        tag = str(ctx.get("tag", ""))
        key = str(ctx.get("discriminator", "type")).strip("'")
        hint = _suggest(tag, tags)
        return f"unknown {key} '{tag}'; expected one of {', '.join(tags)}{hint}"
    if kind == "union_tag_not_found":
        return f"missing the key '{str(ctx.get('discriminator', 'type')).strip(chr(39))}'"
    if kind == "finite_number":
        return "must be a finite number (NaN and infinity are not allowed here)"
    if kind == "string_pattern_mismatch":
        return f"must match {ctx.get('pattern')}, got {describe(value)}"
    msg = str(err["msg"]).removeprefix("Value error, ")
    msg = msg.replace("Input should be", "must be")
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        msg += f", got {describe(value)}"
    return msg


def _merge_union_issues(issues: list[SpecIssue]) -> list[SpecIssue]:
    """One issue per path for the branches of a union (``expected A`` + ``expected B`` →
    ``expected A or B``)."""
    out: dict[tuple[str, str], SpecIssue] = {}
    for i in issues:
        head, sep, got = i.message.partition(", got ")
        key = (i.path, got) if head.startswith("expected ") and sep else (i.path, i.message)
        if key in out and key[1] == got:
            prev = out[key]
            merged = f"{prev.message.partition(', got ')[0]} or {head.removeprefix('expected ')}"
            out[key] = SpecIssue(i.path, f"{merged}, got {got}", i.line, i.column)
        else:
            out[key] = i

    def deeper(path: str) -> bool:
        return any(j.path.startswith((f"{path}.", f"{path}[")) for j in out.values())

    # a branch that failed on the type, beside one that got inside the value: keep the latter
    return [i for i in out.values() if not (i.message.startswith("expected ") and deeper(i.path))]


def _issue_of(err: dict[str, Any], doc: YamlDocument) -> SpecIssue:
    keep_last = err["type"] in ("missing", "extra_forbidden")
    path = _path_of(tuple(err["loc"]), doc.data, keep_last=keep_last)
    if err["type"] == "union_tag_invalid":  # point at the discriminating key itself
        key = str((err.get("ctx") or {}).get("discriminator", "")).strip("'")
        if join_path(path, key) in doc.positions:
            path = join_path(path, key)
    return SpecIssue(path, _message(err), *doc.position(path))


# --- schema and summary ------------------------------------------------------------------


SPEC_SCHEMA_ID = "urn:umpc:spec:v1"
"""``$id`` of the spec schema: the spec format's version 1 (``version: 1``)."""


def spec_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of the spec, for editors and CI linting."""
    from umpc_cli.spec.field_docs import describe_fields

    schema = describe_fields(Spec.model_json_schema())
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SPEC_SCHEMA_ID,
            **schema}


def _fmt(M: np.ndarray | None) -> str:
    if M is None:
        return "—"
    return np.array2string(
        np.asarray(M), precision=4, suppress_small=True, separator=", ", max_line_width=80
    ).replace("\n", "")


def _measurement_rows(problem: Problem) -> list[tuple[str, str]]:
    """``measurement`` and the observer gain, for ``validate`` (none without them)."""
    meas = problem.measurement
    if meas is None:
        return []
    noise = ("none (v = 0)" if meas.exact else
             f"set {_set_text(meas.V)}" if meas.V is not None else "no bounded set")
    gain = ("Kalman (steady state, from the covariances of w and v)" if meas.L is None
            else f"poles {_fmt(meas.poles)} → L {_fmt(meas.L)}" if meas.poles is not None
            else f"L {_fmt(meas.L)}")
    return [("measurement", f"y = C x + v, C {_fmt(meas.C)}, p = {meas.p}; noise {noise}"),
            ("observer", f"x̂⁺ = A x̂ + B u + L (y − C x̂), {gain}")]


def _disturbance_rows(problem: Problem) -> list[tuple[str, str]]:
    """W and its law; with ``disturbance.input`` those of d and the matrix E."""
    if problem.E is None:
        return [("W", _set_text(problem.W)), ("distribution", _dist_text(problem.distribution))]
    rank = int(np.linalg.matrix_rank(problem.E))
    return [
        ("disturbance input E", f"{_fmt(problem.E)}  (w = E d, d ∈ ℝ^{problem.q}; "
                                f"W = E D is {rank}-dimensional in ℝ^{problem.n})"),
        *([("E from", problem.E_form)] if problem.E_form else []),
        ("D (set of d)", _set_text(problem.d_set)),
        ("distribution of d", _dist_text(problem.d_distribution)),
    ]


def describe_law(problem: Problem) -> str:
    """The law w (or d, with ``disturbance.input``) is drawn from, in words."""
    return _dist_text(problem.distribution if problem.E is None else problem.d_distribution)


def _set_text(S: ConvexSet | None) -> str:
    if S is None:
        return "none"
    if isinstance(S, Box):
        return f"box [{_fmt(S.lower)}, {_fmt(S.upper)}]"
    if isinstance(S, NormBall):
        return f"{S.p:g}-norm ball, radius {S.radius:g}, center {_fmt(S.center)}"
    if isinstance(S, Ellipsoid):
        return f"ellipsoid, shape {_fmt(S.shape)}, radius {S.radius:g}"
    if isinstance(S, HPolytope):
        return f"H-polytope, {S.n_facets} rows"
    if isinstance(S, VPolytope):
        return f"V-polytope, {S.V.shape[0]} vertices"
    return type(S).__name__


def _dist_text(D: Distribution | None) -> str:
    if D is None:
        return "none"
    if isinstance(D, Moments):
        return f"moments (mean {_fmt(D.mu)}), sampled as {_dist_text(D.sample_as)}"
    if isinstance(D, Gaussian):
        return f"gaussian, mean {_fmt(D.mu)}, cov {_fmt(D.sigma)}"
    if isinstance(D, TruncatedGaussian):
        return f"truncated gaussian on the set, mean {_fmt(D.base.mu)}"
    if isinstance(D, UniformOnSet):
        return "uniform on the set"
    if isinstance(D, VerticesOf):
        return f"uniform over {D.V.shape[0]} vertices of the set"
    if isinstance(D, Empirical):
        return f"empirical, {D.data.shape[0]} samples"
    return type(D).__name__


def problem_summary(problem: Problem) -> list[tuple[str, str]]:
    """Rows ``(label, value)`` of the normalized problem, for ``umpc validate``."""
    eig = np.linalg.eigvals(problem.A)
    eig_text = ", ".join(f"{z.real:.4g}" if abs(z.imag) < 1e-12 else f"{z:.4g}" for z in eig)

    def rows(P: HPolytope | None) -> str:
        return "none" if P is None else f"{P.n_facets} rows"

    mixed = "none" if problem.mixed is None else f"{problem.mixed[2].size} rows"
    n_, m_ = problem.n, problem.m
    states = ", ".join(problem.state_label(i) for i in range(n_))
    inputs = ", ".join(problem.input_label(i) for i in range(m_))
    period = ("discrete time (no dt: time in steps)" if problem.dt is None
              else f"dt = {problem.dt:g} s ({1 / problem.dt:.4g} Hz)")
    x0 = (problem.initial_state.describe() if problem.initial_state is not None
          else _fmt(problem.x0) if problem.x0 is None
          else f"{_fmt(problem.x0)}  ({problem.describe_state(problem.x0)})")
    return [
        ("name", problem.name),
        ("system", f"n = {n_} states, m = {m_} inputs"),
        ("states", states),
        ("inputs", inputs),
        *([("outputs", ", ".join(problem.output_label(i)
                                 for i in range(problem.output_map.p))
            + f"  (y = C x + D u, C {_fmt(problem.outputs.C)}, D {_fmt(problem.outputs.D)})")]
          if problem.outputs is not None else []),
        ("sampling", period),
        ("A", _fmt(problem.A)),
        ("B", _fmt(problem.B)),
        ("eigenvalues of A", f"{eig_text}  (spectral radius {np.max(np.abs(eig)):.4g})"),
        ("state constraints", rows(problem.X)),
        ("input constraints", rows(problem.U)),
        *([("output constraints", f"{rows(problem.Y_out)} on y (lowered to mixed rows "
            "H_y C x + H_y D u ≤ h)")] if problem.Y_out is not None else []),
        ("mixed constraints", mixed),
        ("stage constraint rows", str(problem.stage_constraints().n_rows)),
        *([("rate augmentation", f"ξ = (x, u_{{k−1}}) driven by Δu: state set X × U, input "
            f"set Δ ({rows(problem.rate.Delta)}), R_delta {_fmt(problem.rate.R_delta)}, "
            f"u_prev {_fmt(problem.rate.u_prev)}")] if problem.rate is not None else []),
        *_disturbance_rows(problem),
        *_measurement_rows(problem),
        ("Q", _fmt(problem.Q)),
        ("R", _fmt(problem.R)),
        ("P", "lqr" if problem.P is None else _fmt(problem.P)),
        ("K", "lqr" if problem.K is None else _fmt(problem.K)),
        ("K_f", "lqr" if problem.K_f is None else _fmt(problem.K_f)),
        ("x_ref", "origin" if problem.x_ref is None else _fmt(problem.x_ref)),
        ("method", problem.method),
        ("horizon", str(problem.N)),
        ("options", json.dumps(dict(problem.options), sort_keys=True)),
        ("x0", x0),
        ("simulation", f"{problem.steps} steps, {problem.runs} runs, seed {problem.seed}"),
        *_reference_rows(problem),
    ]


def _reference_rows(problem: Problem) -> list[tuple[str, str]]:
    """``reference``: tracked outputs and the setpoint schedule (none: regulation to 0)."""
    ref = problem.reference
    if ref is None:
        return []
    labels = problem.output_map.names
    rows = [("tracked outputs", ", ".join(labels[i] for i in ref.outputs)),
            ("setpoint r", _fmt(ref.r))]
    if ref.schedule:
        rows.append(("reference schedule", "; ".join(f"step {k}: {_fmt(r)}"
                                                     for k, r in ref.schedule)))
    return rows
