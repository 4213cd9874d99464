"""Matrix and vector fields of the spec: shorthands, rectangular shape, strict finite numbers.

A matrix field accepts a list of rows, a scalar (1×1), ``{eye: n, scale: s}`` or
``{diag: [...]}``; a vector field accepts a flat list or a scalar (length 1). Values are
stored as tuples of Python floats so that the frozen models stay hashable.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import PlainValidator, WithJsonSchema
from pydantic_core import PydanticCustomError

Rows = tuple[tuple[float, ...], ...]
Vec = tuple[float, ...]

_INF_WORDS = {"inf", "+inf", "-inf", "infinity", "-infinity", "+infinity"}


def _fail(message: str) -> PydanticCustomError:
    return PydanticCustomError("matrix", message)


def describe(v: Any) -> str:  # noqa: ANN401
    """A short description of a YAML value for messages: ``string 'no'``, ``a list``."""
    if isinstance(v, bool):
        return f"boolean {str(v).lower()}"
    if isinstance(v, str):
        return f"string {v!r}"
    if v is None:
        return "null"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, list):
        return "a list"
    return repr(v)


def number(v: Any, where: str, *, allow_inf: bool = False) -> float:  # noqa: ANN401
    """A strict real number: int or float, never bool or string; finite unless allowed."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        hint = ""
        if isinstance(v, str) and v.strip().lower() in _INF_WORDS:
            hint = " (write .inf or -.inf for infinity)"
        raise _fail(f"{where}expected a number, got {describe(v)}{hint}")
    try:
        x = float(v)
    except OverflowError:
        digits = int(abs(v).bit_length() * math.log10(2)) + 1
        raise _fail(f"{where}an integer of about {digits} digits is too large for a float "
                    "(|x| ≤ 1.8e308)") from None
    if math.isnan(x):
        raise _fail(f"{where}NaN is not allowed")
    if math.isinf(x) and not allow_inf:
        raise _fail(f"{where}infinite values are not allowed here")
    return x


def _count(v: Any, name: str) -> int:  # noqa: ANN401
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise _fail(f"{name} must be a positive integer, got {describe(v)}")
    return v


MAX_SHORTHAND_DIM = 1000
"""Largest n of ``{eye: n}`` / ``{diag: [...]}`` (n² entries are built: 10⁶ at most),
checked before anything is expanded (``eye: 100000000`` asked for 8·10¹⁶ bytes)."""


def _dim(n: int, name: str) -> int:
    if n > MAX_SHORTHAND_DIM:
        raise _fail(f"{name} = {n} would expand to a {n}×{n} matrix; at most "
                    f"{MAX_SHORTHAND_DIM} rows are allowed")
    return n


def _shorthand(v: dict[str, Any]) -> Rows:
    keys = set(v)
    if keys <= {"eye", "scale"} and "eye" in keys:
        n = _dim(_count(v["eye"], "eye"), "eye")
        s = number(v.get("scale", 1.0), "scale: ")
        return tuple(tuple(s if i == j else 0.0 for j in range(n)) for i in range(n))
    if keys == {"diag"}:
        if isinstance(v["diag"], list | tuple):
            _dim(len(v["diag"]), "the length of diag")
        d = vector_of(v["diag"], allow_inf=False)
        if not d:
            raise _fail("diag must not be empty")
        return tuple(tuple(d[i] if i == j else 0.0 for j in range(len(d))) for i in range(len(d)))
    raise _fail(
        f"unknown matrix shorthand with keys {sorted(keys)}; use {{eye: n, scale: s}} "
        "or {diag: [...]}"
    )


def matrix_of(v: Any, *, allow_inf: bool = False) -> Rows:  # noqa: ANN401
    """A rectangular, nonempty 2-D array of strict numbers (shorthands expanded)."""
    if isinstance(v, dict):
        return _shorthand(v)
    if not isinstance(v, list):
        return ((number(v, "", allow_inf=allow_inf),),)
    if not v:
        raise _fail("must be a nonempty 2-D array (a list of rows)")
    if not all(isinstance(r, list) for r in v):
        if not any(isinstance(r, list) for r in v):
            raise _fail("must be a 2-D array (a list of rows), got a flat list; write [[...], ...]")
        bad = next(i for i, r in enumerate(v) if not isinstance(r, list))
        raise _fail(f"must be a 2-D rectangular array; row {bad + 1} is not a list")
    width = len(v[0])
    for i, r in enumerate(v[1:], start=2):
        if len(r) != width:
            raise _fail(
                f"must be a 2-D rectangular array; row {i} has {len(r)} entries, row 1 has {width}"
            )
    if width == 0:
        raise _fail("must be a nonempty 2-D array; row 1 is empty")
    return tuple(
        tuple(number(x, f"entry [{i}][{j}]: ", allow_inf=allow_inf) for j, x in enumerate(r))
        for i, r in enumerate(v)
    )


def vector_of(v: Any, *, allow_inf: bool = False) -> Vec:  # noqa: ANN401
    """A nonempty flat list of strict numbers (a scalar is a vector of length 1)."""
    if not isinstance(v, list):
        if isinstance(v, dict):
            raise _fail("expected a vector (a flat list of numbers), got a mapping")
        return (number(v, "", allow_inf=allow_inf),)
    if not v:
        raise _fail("must be a nonempty list of numbers")
    if any(isinstance(x, list) for x in v):
        if all(isinstance(x, list) and len(x) == 1 for x in v):
            v = [x[0] for x in v]  # a column written as rows
        else:
            raise _fail("expected a vector (a flat list of numbers), got a nested list")
    return tuple(number(x, f"entry [{i}]: ", allow_inf=allow_inf) for i, x in enumerate(v))


def _matrix_or_lqr(v: Any) -> Rows | str:  # noqa: ANN401
    if v == "lqr":
        return "lqr"
    if isinstance(v, str):
        raise _fail(f"expected 'lqr' or a matrix, got {describe(v)}")
    return matrix_of(v)


_NUM = {"type": "number"}
_MATRIX_SCHEMA: dict[str, Any] = {
    "description": "a matrix: list of rows, a scalar (1×1), {eye: n, scale: s} or {diag: [...]}",
    "anyOf": [
        {"type": "array", "items": {"type": "array", "items": _NUM, "minItems": 1}, "minItems": 1},
        _NUM,
        {
            "type": "object",
            "properties": {"eye": {"type": "integer", "minimum": 1,
                                   "maximum": MAX_SHORTHAND_DIM}, "scale": _NUM},
            "required": ["eye"],
            "additionalProperties": False,
        },
        {
            "type": "object",
            "properties": {"diag": {"type": "array", "items": _NUM, "minItems": 1}},
            "required": ["diag"],
            "additionalProperties": False,
        },
    ],
}
_VECTOR_SCHEMA: dict[str, Any] = {
    "description": "a vector: a flat list of numbers (a scalar for length 1)",
    "anyOf": [{"type": "array", "items": _NUM, "minItems": 1}, _NUM],
}
_BOUND_SCHEMA: dict[str, Any] = {
    "description": "a vector of bounds; .inf / -.inf allowed (no bound)",
    "anyOf": [{"type": "array", "items": _NUM, "minItems": 1}, _NUM],
}

Matrix = Annotated[Rows, PlainValidator(matrix_of), WithJsonSchema(_MATRIX_SCHEMA)]
Vector = Annotated[Vec, PlainValidator(vector_of), WithJsonSchema(_VECTOR_SCHEMA)]
BoundVector = Annotated[
    Vec, PlainValidator(lambda v: vector_of(v, allow_inf=True)), WithJsonSchema(_BOUND_SCHEMA)
]
MatrixOrLqr = Annotated[
    Rows | str,
    PlainValidator(_matrix_or_lqr),
    WithJsonSchema({"anyOf": [{"const": "lqr"}, _MATRIX_SCHEMA]}),
]
