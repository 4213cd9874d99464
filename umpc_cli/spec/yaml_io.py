"""Strict YAML reading: YAML 1.2 core scalars, no duplicate keys, no aliases, positions kept.

PyYAML implements YAML 1.1, where ``1e-3`` is a string, ``no`` is ``False``, ``010`` is 8 and
``1:30`` is 90. :class:`StrictLoader` resolves plain scalars by the YAML 1.2 *core* schema
instead, and :func:`parse_yaml` builds plain Python data together with a map from every
field path (``system.A[1][0]``) to the 1-based (line, column) of its node.
"""

from __future__ import annotations

import math
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from umpc_cli.errors import BadInputError, SpecError, SpecIssue

MAX_BYTES = 2 * 1024 * 1024
MAX_NODES = 25_000
"""Most YAML nodes in a spec (the shipped configs have at most ~200). Counted while the
document is composed, so any file under :data:`MAX_BYTES` is accepted or refused within
about 2 s (PyYAML composes ~10⁴ nodes/s on a loaded core; 250,000 nodes took 40 s)."""

_STR, _INT, _FLOAT = "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_BOOL, _NULL = "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null"
_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"

# YAML 1.2.2 §10.3.2 (core schema), tag resolution of plain scalars.
_CORE = [
    (_NULL, r"^(?:~|null|Null|NULL|)$", list("~nN") + [""]),
    (_BOOL, r"^(?:true|True|TRUE|false|False|FALSE)$", list("tTfF")),
    (_INT, r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", list("-+0123456789")),
    (
        _FLOAT,
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        list("-+.0123456789"),
    ),
]


class StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 core-schema resolution and no aliases."""

    yaml_implicit_resolvers: dict = {}

    nodes = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: ANN401
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise _Reject(f"too many YAML nodes (more than {MAX_NODES}); a spec describes "
                          "one problem: large data belongs in a .npy samples file",
                          self.peek_event().start_mark)
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Reject(
                "YAML aliases (*name) are not supported in a spec; write the value out",
                event.start_mark,
            )
        return super().compose_node(parent, index)


for _tag, _pattern, _first in _CORE:
    StrictLoader.add_implicit_resolver(_tag, re.compile(_pattern), _first)


class _Reject(Exception):
    def __init__(self, message: str, mark: yaml.Mark | None) -> None:
        super().__init__(message)
        self.message = message
        self.mark = mark


@dataclass
class YamlDocument:
    """Plain data (dicts, lists, str, int, float, bool, None) and node positions."""

    data: Any
    positions: dict[str, tuple[int, int]] = field(default_factory=dict)

    def position(self, path: str) -> tuple[int | None, int | None]:
        """Position of ``path``, or of its nearest ancestor that has a node."""
        p = path
        while True:
            if p in self.positions:
                return self.positions[p]
            if not p:
                return None, None
            p = parent_path(p)


def parent_path(path: str) -> str:
    """``a.b[2]`` → ``a.b`` → ``a`` → ``''``."""
    if path.endswith("]"):
        return path[: path.rindex("[")]
    return path.rpartition(".")[0]


def join_path(base: str, key: str | int) -> str:
    """Child path of ``base``: ``a`` + ``b`` → ``a.b``, ``a`` + 1 → ``a[1]``."""
    if isinstance(key, int):
        return f"{base}[{key}]"
    return f"{base}.{key}" if base else key


def _pos(mark: yaml.Mark) -> tuple[int, int]:
    return mark.line + 1, mark.column + 1


def _scalar(node: yaml.ScalarNode) -> Any:  # noqa: ANN401
    v, tag = node.value, node.tag
    if tag == _STR:
        return v
    if tag == _NULL:
        return None
    if tag == _BOOL:
        if v.lower() not in ("true", "false"):
            raise _Reject(f"not a boolean: {v!r} (use true or false)", node.start_mark)
        return v.lower() == "true"
    if tag == _INT:
        try:
            if v.startswith(("0o", "0x")):
                return int(v[2:], 8 if v[1] == "o" else 16)
            return int(v, 10)
        except ValueError:
            raise _Reject(f"not an integer: {v!r}", node.start_mark) from None
    if tag == _FLOAT:
        low = v.lower()
        if low.endswith(".inf"):
            return -math.inf if low.startswith("-") else math.inf
        if low == ".nan":
            return math.nan
        try:
            return float(v)
        except ValueError:
            raise _Reject(f"not a number: {v!r}", node.start_mark) from None
    raise _Reject(f"unsupported YAML tag {tag!r}", node.start_mark)


def _build(
    node: yaml.Node,
    path: str,
    positions: dict[str, tuple[int, int]],
    mark: yaml.Mark | None = None,
) -> Any:  # noqa: ANN401
    """Plain data of ``node``; records the position of ``path`` (``mark`` if given)."""
    if len(positions) > MAX_NODES:
        raise _Reject(f"too many YAML nodes (more than {MAX_NODES})", node.start_mark)
    positions[path] = _pos(mark or node.start_mark)
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node)
    if isinstance(node, yaml.SequenceNode):
        if node.tag != _SEQ:
            raise _Reject(f"unsupported YAML tag {node.tag!r}", node.start_mark)
        return [_build(item, join_path(path, i), positions) for i, item in enumerate(node.value)]
    if isinstance(node, yaml.MappingNode):
        if node.tag != _MAP:
            raise _Reject(f"unsupported YAML tag {node.tag!r}", node.start_mark)
        out: dict[str, Any] = {}
        seen: dict[str, int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise _Reject("a mapping key must be a plain name", key_node.start_mark)
            key = key_node.value
            line = key_node.start_mark.line + 1
            child = join_path(path, key)
            if key in seen:
                raise _Reject(
                    f"duplicate key '{child}' (lines {seen[key]} and {line})",
                    key_node.start_mark,
                )
            seen[key] = line
            # a block collection is best pointed at by its key's line
            block = isinstance(value_node, yaml.CollectionNode) and not value_node.flow_style
            out[key] = _build(value_node, child, positions, key_node.start_mark if block else None)
        return out
    raise _Reject("unsupported YAML node", node.start_mark)  # pragma: no cover


def _issue(message: str, mark: yaml.Mark | None, path: str = "") -> SpecIssue:
    line, col = _pos(mark) if mark is not None else (None, None)
    return SpecIssue(path, message, line, col)


def _reader_issue(text: str, e: yaml.reader.ReaderError) -> SpecIssue:
    line = text.count("\n", 0, e.position) + 1
    col = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
    return SpecIssue("", f"character {e.character!r} is not allowed in YAML", line, col)


def parse_yaml(text: str, source: str = "spec") -> YamlDocument:
    """Parse one YAML document strictly.

    Raises
    ------
    SpecError
        On a syntax error, a duplicate key, an alias, an unsupported tag or an empty document;
        one issue with its line and column.
    """
    try:
        loader = StrictLoader(text)
    except yaml.reader.ReaderError as e:
        raise SpecError([_reader_issue(text, e)], source) from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise SpecError([SpecIssue("", "the spec is empty")], source)
        positions: dict[str, tuple[int, int]] = {}
        data = _build(node, "", positions)
    except _Reject as e:
        path = ""
        m = re.match(r"duplicate key '([^']*)'", e.message)
        if m:
            path = m.group(1)
        raise SpecError([_issue(e.message, e.mark, path)], source) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        msg = e.problem or e.context or "unreadable YAML"
        if e.context and e.problem:
            ctx = e.context
            if e.context_mark is not None:
                ctx += (
                    f" started at line {e.context_mark.line + 1}, col {e.context_mark.column + 1}"
                )
            msg = f"{msg} ({ctx})"
        raise SpecError([_issue(f"YAML syntax error: {msg}", mark)], source) from None
    except yaml.reader.ReaderError as e:
        raise SpecError([_reader_issue(text, e)], source) from None
    except RecursionError:
        raise SpecError([SpecIssue("", "the spec is nested too deeply (a spec needs a few "
                                       "levels; this one exceeds Python's recursion limit)")],
                        source) from None
    except yaml.YAMLError as e:  # pragma: no cover - every PyYAML error above has a mark
        raise SpecError([SpecIssue("", f"YAML error: {e}")], source) from None
    finally:
        loader.dispose()
    return YamlDocument(data, positions)


def read_text(path: str | Path, what: str = "spec") -> tuple[str, bytes]:
    """Text and raw bytes of a small UTF-8 file.

    Raises
    ------
    BadInputError
        Missing, a directory, unreadable, larger than 2 MB, or not UTF-8.
    """
    p = Path(path)
    try:
        if p.is_dir():
            raise BadInputError(f"cannot read {what} '{p}': it is a directory")
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):
            raise BadInputError(f"cannot read {what} '{p}': not a regular file (a FIFO or "
                                "device would block or never end)")
        size = st.st_size
        if size > MAX_BYTES:
            raise BadInputError(
                f"{what} '{p}' is too large ({size} bytes; the limit is {MAX_BYTES} bytes)"
            )
        raw = p.read_bytes()
    except FileNotFoundError:
        raise BadInputError(f"cannot read {what} '{p}': no such file") from None
    except OSError as e:
        raise BadInputError(f"cannot read {what} '{p}': {e.strerror or e}") from None
    if len(raw) > MAX_BYTES:
        raise BadInputError(f"{what} '{p}' is too large (the limit is {MAX_BYTES} bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise BadInputError(f"{what} '{p}' is not UTF-8 (at byte {e.start})") from None
    return text.removeprefix("\ufeff"), raw
