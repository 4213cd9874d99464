"""Every field of ``umpc schema`` (the spec's own) has a description, each optional field its
default, each scalar number its unit (issue 28.4): editors show them on hover. The walk
covers the root and every ``$defs`` model, so a new field without a description fails."""

from __future__ import annotations

from typing import Any

from umpc_cli.spec import spec_json_schema
from umpc_cli.spec.field_docs import FIELD_DOCS


def _properties() -> list[tuple[str, dict[str, Any], bool]]:
    """``(Model.field, property, required)``; a field of a one-of model (a set, a law of
    x₀: exactly one key) counts as required."""
    schema = spec_json_schema()
    out = []
    for model, sub in {"Spec": schema, **schema["$defs"]}.items():
        required = set(sub.get("required", ()))
        one_of = sub.get("maxProperties") == 1
        for field, prop in sub.get("properties", {}).items():
            if one_of:
                assert "Exactly one of" in prop.get("description", ""), (model, field)
            out.append((f"{model}.{field}", prop, field in required or one_of))
    return out


def _scalar_number(prop: dict[str, Any]) -> bool:
    kinds = [prop] + list(prop.get("anyOf", ()))
    types = {k.get("type") for k in kinds} - {"null", None}
    return bool(types) and types <= {"number", "integer"}


def test_every_field_is_described() -> None:
    props = _properties()
    assert len(props) > 100
    bare = [name for name, prop, _ in props if not prop.get("description", "").strip()]
    coverage = 1 - len(bare) / len(props)
    assert not bare, f"{coverage:.0%} described; no description: {bare}"


def test_every_optional_field_states_its_default() -> None:
    missing = [name for name, prop, required in _properties()
               if not required and "Default:" not in prop["description"]]
    assert not missing, missing


def test_every_scalar_number_states_its_unit() -> None:
    missing = [name for name, prop, _ in _properties()
               if _scalar_number(prop) and "Unit:" not in prop["description"]]
    assert not missing, missing
    docs = {name: prop["description"] for name, prop, _ in _properties()}
    assert "Unit: s." in docs["ContinuousSystem.dt"]
    assert "Unit: steps." in docs["Spec.horizon"]


def test_no_stale_entries() -> None:
    names = {name for name, _, _ in _properties()}
    assert set(FIELD_DOCS) <= names, sorted(set(FIELD_DOCS) - names)


def test_shape_hints_are_kept() -> None:
    docs = {name: prop["description"] for name, prop, _ in _properties()}
    assert docs["DiscreteSystem.A"].startswith("State matrix A (n × n)")
    assert "{eye: n, scale: s}" in docs["DiscreteSystem.A"]
