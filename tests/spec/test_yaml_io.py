"""Strict YAML: 1.2 core scalars, duplicate keys, syntax errors, positions, file limits."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from umpc_cli.errors import BadInputError, SpecError
from umpc_cli.spec import load_spec
from umpc_cli.spec.yaml_io import MAX_BYTES, parent_path, parse_yaml, read_text


def value(text: str) -> object:
    return parse_yaml(f"v: {text}\n").data["v"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1e-3", 1e-3),
        ("1.5E+3", 1500.0),
        (".5", 0.5),
        ("-2.", -2.0),
        ("1.0e-6", 1e-6),
        ("010", 10),
        ("-007", -7),
        ("0o10", 8),
        ("0x1F", 31),
        ("+3", 3),
    ],
)
def test_numbers_follow_yaml_1_2_core(text: str, expected: float) -> None:
    got = value(text)
    assert got == expected
    assert type(got) is type(expected)


@pytest.mark.parametrize("text", [".inf", "+.inf", ".Inf", "-.inf", "-.INF"])
def test_infinities(text: str) -> None:
    got = value(text)
    assert math.isinf(got) and (got < 0) == text.startswith("-")


def test_nan() -> None:
    assert math.isnan(value(".nan"))


@pytest.mark.parametrize(
    ("text", "expected"),
    [("true", True), ("True", True), ("TRUE", True), ("false", False), ("FALSE", False)],
)
def test_booleans_only_true_false(text: str, expected: bool) -> None:
    assert value(text) is expected


@pytest.mark.parametrize(
    "text", ["yes", "no", "on", "off", "y", "n", "1:30", "1_000", "2001-12-14", "0b101", "=", "<<"]
)
def test_yaml_1_1_forms_stay_strings(text: str) -> None:
    assert value(text) == text


@pytest.mark.parametrize("text", ["~", "null", "Null", "NULL", ""])
def test_nulls(text: str) -> None:
    assert value(text) is None


def test_quoted_numbers_are_strings() -> None:
    assert value('"1e-3"') == "1e-3"
    assert value("'10'") == "10"


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(min_value=-(10**30), max_value=10**30))
def test_integers_round_trip(i: int) -> None:
    assert value(str(i)) == i


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_floats_round_trip(x: float) -> None:
    got = value(repr(x))
    assert got == x and isinstance(got, float | int)


def test_duplicate_key_names_both_lines() -> None:
    text = "system:\n  A: 1\n  B: 2\n  A: 3\n"
    with pytest.raises(SpecError) as e:
        parse_yaml(text)
    (issue,) = e.value.issues
    assert issue.path == "system.A"
    assert "lines 2 and 4" in issue.message
    assert (issue.line, issue.column) == (4, 3)


def test_syntax_error_has_line_and_column() -> None:
    with pytest.raises(SpecError) as e:
        parse_yaml("a: 1\nb: [1, 2\nc: 3\n")
    (issue,) = e.value.issues
    assert issue.line == 3 and issue.column is not None
    assert "YAML syntax error" in issue.message and "line 2" in issue.message


def test_tab_indentation_is_a_syntax_error() -> None:
    with pytest.raises(SpecError) as e:
        parse_yaml("a:\n\tb: 1\n")
    assert e.value.issues[0].line == 2


def test_aliases_are_rejected() -> None:
    with pytest.raises(SpecError, match="aliases"):
        parse_yaml("a: &x [1, 2]\nb: *x\n")


def test_unsupported_tags_are_rejected() -> None:
    with pytest.raises(SpecError, match="unsupported YAML tag"):
        parse_yaml("a: !!python/object:os.system echo\n")


def test_explicit_core_tags_work() -> None:
    assert parse_yaml("a: !!str 10\nb: !!float 1\n").data == {"a": "10", "b": 1.0}


def test_multiple_documents_are_rejected() -> None:
    with pytest.raises(SpecError):
        parse_yaml("a: 1\n---\nb: 2\n")


def test_positions_of_every_node_and_ancestor_fallback() -> None:
    doc = parse_yaml("version: 1\nsystem:\n  A: [[1, 2], [3, 4]]\n  B:\n    - [5]\n")
    assert doc.position("version") == (1, 10)
    assert doc.position("system") == (2, 1)  # block mapping: the key's line
    assert doc.position("system.A") == (3, 6)
    assert doc.position("system.A[1][0]") == (3, 16)
    assert doc.position("system.B[0][0]") == (5, 8)
    assert doc.position("system.C") == (2, 1)  # no node: nearest ancestor
    assert doc.position("cost.Q[1]") == (1, 1)


def test_parent_path() -> None:
    assert parent_path("cost.Q[1][0]") == "cost.Q[1]"
    assert parent_path("cost.Q") == "cost"
    assert parent_path("cost") == ""


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="no such file"):
        read_text(tmp_path / "nope.yaml")


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="directory"):
        load_spec(tmp_path)


def test_not_utf8(tmp_path: Path) -> None:
    f = tmp_path / "x.yaml"
    f.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(BadInputError, match="not UTF-8 .at byte 9"):
        read_text(f)


def test_too_large(tmp_path: Path) -> None:
    f = tmp_path / "big.yaml"
    f.write_bytes(b"#" * (MAX_BYTES + 1))
    with pytest.raises(BadInputError, match="too large"):
        read_text(f)


@pytest.mark.parametrize("text", ["", "\n", "# only a comment\n"])
def test_empty_spec(tmp_path: Path, text: str) -> None:
    f = tmp_path / "empty.yaml"
    f.write_text(text)
    with pytest.raises(SpecError, match="empty"):
        load_spec(f)


def test_top_level_must_be_a_mapping(tmp_path: Path) -> None:
    f = tmp_path / "list.yaml"
    f.write_text("- 1\n- 2\n")
    with pytest.raises(SpecError, match="mapping"):
        load_spec(f)


def test_bom_is_dropped(tmp_path: Path) -> None:
    f = tmp_path / "bom.yaml"
    f.write_bytes(b"\xef\xbb\xbfa: 1\n")
    text, raw = read_text(f)
    assert parse_yaml(text).data == {"a": 1} and raw.startswith(b"\xef")
