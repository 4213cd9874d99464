"""Specs from a YAML file or from a Python mapping (numpy arrays and python-control systems
accepted), validated exactly as ``umpc validate`` validates a file."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from umpc._guard import public, public_class
from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.core.problem import Problem
from umpc_cli.errors import BadInputError, SpecError
from umpc_cli.spec import LoadedSpec, load_document, validate_document
from umpc_cli.spec import Spec as SpecModel
from umpc_cli.spec.models import METHODS
from umpc_cli.spec.to_problem import to_problem
from umpc_cli.spec.yaml_io import YamlDocument


def _plain(obj: Any) -> Any:  # noqa: ANN401
    """numpy values → lists and numbers; a python-control ``StateSpace`` → ``{A, B}``."""
    if _is_state_space(obj):
        return _state_space(obj)
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return to_jsonable(obj)


def _is_state_space(obj: Any) -> bool:  # noqa: ANN401
    """Duck-typed test (python-control is an optional dependency)."""
    return all(hasattr(obj, a) for a in ("A", "B", "C", "D", "dt")) and not isinstance(
        obj, Mapping)


def _state_space(sys: Any) -> dict[str, Any]:  # noqa: ANN401
    """The ``system`` section of a discrete-time python-control ``StateSpace``.

    Only A and B are used (umpc controls the state); a continuous-time system (dt = 0) is
    refused: write ``{Ac, Bc, dt, discretization}`` instead.
    """
    dt = sys.dt
    if dt is None or (dt is not True and float(dt) == 0.0):
        raise BadInputError("system: a continuous-time StateSpace (dt = 0) is not accepted; "
                            "discretize it first (control.sample_system) or give "
                            "{Ac, Bc, dt, discretization}")
    return {"A": np.asarray(sys.A, dtype=float).tolist(),
            "B": np.asarray(sys.B, dtype=float).tolist()}


@public_class
@dataclass(frozen=True, eq=False)
class Spec:
    """A validated spec (version 1), as read from YAML or built with :meth:`from_dict`.

    ``data`` is the plain mapping, ``model`` the validated pydantic model, ``folder`` the
    folder that relative paths in it (samples files) refer to, ``sha256`` its identity
    (the file's bytes for a YAML file, the canonical JSON for a mapping).
    """

    data: dict[str, Any]
    model: SpecModel
    folder: Path
    sha256: str
    source: str
    doc: YamlDocument | None = None  # node positions, for messages (YAML files only)
    path: Path | None = None  # the YAML file, where the spec came from one

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, folder: str | Path = ".") -> Spec:
        """Validate a spec given as a mapping (the YAML structure as Python values).

        numpy arrays are accepted wherever YAML takes lists, and ``system`` may be a
        discrete-time python-control ``StateSpace``.

        Raises
        ------
        umpc.errors.SpecError
            Every problem at once, each with its field path.

        >>> import numpy as np, umpc
        >>> s = umpc.Spec.from_dict({"version": 1, "name": "di",
        ...     "system": {"A": np.array([[1., 1.], [0., 1.]]), "B": [[0.5], [1]]},
        ...     "constraints": {"input": {"box": {"lower": [-1], "upper": [1]}}},
        ...     "cost": {"Q": {"eye": 2}, "R": 0.01}, "horizon": 5,
        ...     "controller": {"method": "nominal"}})
        >>> s.name, s.method
        ('di', 'nominal')
        """
        if not isinstance(d, Mapping):
            raise BadInputError(f"Spec.from_dict: expected a mapping, got {type(d).__name__}")
        data = _plain(d)
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        model = validate_document(YamlDocument(data, {}), "spec (dict)", defer_method=True)
        return cls(data, model, Path(folder).resolve(),
                   hashlib.sha256(text.encode("utf-8")).hexdigest(), "spec (dict)")

    @property
    def name(self) -> str:
        """The spec's name (names the output folder)."""
        return self.model.name

    @property
    def method(self) -> str:
        """The method the spec names (``controller.method``)."""
        return self.model.controller.method

    def problem(self, method: str | None = None) -> Problem:
        """The normalized core problem (continuous time discretized, sets built) for
        ``method`` (default: the spec's own). The checks that depend on the method are
        made here, for the method that runs (a field it does not use is refused, exit 2),
        as ``--method`` does on the command line: a Spec is validated without them.

        Raises
        ------
        umpc.errors.SpecError
            A field the method does not use (or another of its refusals), every one at once.
        """
        from umpc_cli.spec.semantic import method_issues

        run = self.method if method is None else method
        if run not in METHODS:
            raise BadInputError(f"method: unknown method '{run}'; expected one of "
                                f"{', '.join(METHODS)}")
        doc = self.doc if self.doc is not None else YamlDocument(self.data, {})
        loaded = LoadedSpec(self.model, doc, self.folder, self.sha256, self.source)
        issues = method_issues(self.model, run, " (method=)" if run != self.method else "")
        if issues:
            raise SpecError([loaded.issue(p, msg) for p, msg in issues], self.source)
        prob = to_problem(loaded)
        return prob if method is None else replace(prob, method=method)


@public
def load_spec(path: str | Path) -> Spec:
    """Read and validate a YAML spec (strict YAML 1.2, every issue with line and column).

    Raises
    ------
    umpc.errors.BadInputError
        Missing or unreadable file.
    umpc.errors.SpecError
        Invalid spec.
    """
    return load_spec_for(path, None)


def load_spec_for(path: str | Path, method: str | None) -> Spec:
    """:func:`load_spec` with the fields checked against ``method`` (``--method`` /
    ``method=``: the method that runs) instead of the spec's own; an unknown name is left
    for :meth:`Spec.problem` to refuse."""
    known = method if method in METHODS else None
    loaded = load_document(path, method=known, how=" (--method)", defer_method=known is None)
    return Spec(loaded.doc.data, loaded.spec, loaded.folder, loaded.sha256, loaded.source,
                loaded.doc, Path(path).resolve())
