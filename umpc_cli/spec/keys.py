"""The keys valid at one place of a spec, for did-you-mean hints.

A pydantic error ``loc`` is walked down the models from :class:`Spec`: a string is a field
(or the tag of a union member: ``gaussian`` in ``disturbance.distribution.gaussian.meen``,
``continuous`` in ``system.continuous.dtt``), an integer an index into a list. An unknown
key is then compared with the fields of the model(s) that hold it, never with a key of
another block (``constraints.input_rate`` must not suggest ``controller.chance.input_risk``).
"""

from __future__ import annotations

import types
import typing
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Tag

from umpc_cli.spec.models import Spec


def _members(tp: Any) -> list[tuple[Any, str | None]]:  # noqa: ANN401
    """The alternatives of an annotation, each with its union tag (if it has one)."""
    out: list[tuple[Any, str | None]] = []
    stack: list[tuple[Any, str | None]] = [(tp, None)]
    while stack:
        t, tag = stack.pop()
        origin = get_origin(t)
        if origin is Annotated:
            inner, *meta = get_args(t)
            tags = [m.tag for m in meta if isinstance(m, Tag)]
            stack.append((inner, tags[0] if tags else tag))
        elif origin in (Union, types.UnionType):
            stack.extend((a, tag) for a in get_args(t))
        else:
            out.append((t, tag))
    return out


def _literal_tag(model: type[BaseModel]) -> str | None:
    """The value of a ``type: Literal[...]`` field (the ``type`` discriminator)."""
    field = model.model_fields.get("type")
    if field is None or get_origin(field.annotation) is not Literal:
        return None
    values = get_args(field.annotation)
    return str(values[0]) if len(values) == 1 else None


def _is_model(t: Any) -> bool:  # noqa: ANN401
    return isinstance(t, type) and issubclass(t, BaseModel)


def _step(current: list[Any], part: str | int) -> list[Any]:
    alts = [a for t in current for a in _members(t)]
    if isinstance(part, int):
        return [get_args(t)[0] for t, _ in alts
                if get_origin(t) in (list, tuple) and get_args(t)]
    tagged = [t for t, tag in alts
              if tag == part or (_is_model(t) and _literal_tag(t) == part)]
    if tagged:  # a union tag: the same place, narrowed to that member
        return tagged
    return [t.model_fields[part].annotation for t, _ in alts
            if _is_model(t) and part in t.model_fields]


def keys_at(loc: typing.Sequence[str | int]) -> list[str]:
    """The keys valid in the mapping that holds ``loc[-1]`` (sorted; empty if unknown)."""
    current: list[Any] = [Spec]
    for part in loc[:-1]:
        current = _step(current, part)
    keys: set[str] = set()
    for t, _ in (a for c in current for a in _members(c)):
        if _is_model(t):
            keys |= set(t.model_fields)
    return sorted(keys)
