"""Issue 23.7: the Python API raises only :mod:`umpc.errors` types. Every public function
and method of ``umpc`` (CONTRACT.md "Additions") called with wrong types, ``None``, lists and
dicts nested 5000 deep, NUL bytes, NaN, 10³⁰ and ragged arrays: whatever it raises is a
``umpc.errors.UmpcError`` (before: raw TypeError from pathlib, AttributeError on a
non-design, RecursionError from repr, ValueError from numpy)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import umpc
from umpc import sets as S

from . import EX1


def _deep(n: int, leaf: Any, wrap: Any) -> Any:  # noqa: ANN401
    x = leaf
    for _ in range(n):
        x = wrap(x)
    return x


BAD = {"None": None, "str": "x", "1.5": 1.5, "-1": -1, "object": object(), "[]": [],
       "{}": {}, "deeplist": _deep(5000, 1, lambda x: [x]),
       "deepdict": _deep(5000, {}, lambda x: {"a": x}), "nan": float("nan"), "1e30": 10**30,
       "bytes0": b"\x00", "str0": "\x00", "ragged": [[1, 2], [3]], "strs": ["a", "b"],
       "True": True}


@pytest.fixture(scope="module")
def table(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("api")
    spec = umpc.load_spec(EX1)
    d = umpc.design(spec)
    ctrl = d.controller()
    box = S.Box([-1, -1], [1, 1])
    W = S.Box([-0.1, -0.1], [0.1, 0.1])
    calls = {
        "load_spec": lambda a: umpc.load_spec(a),
        "Spec.from_dict": lambda a: umpc.Spec.from_dict(a),
        "Spec.from_dict.folder": lambda a: umpc.Spec.from_dict({"version": 1}, folder=a),
        "design": lambda a: umpc.design(a),
        "design.method": lambda a: umpc.design(spec, method=a),
        "Design.save": lambda a: d.save(a),
        "Design.controller": lambda a: d.controller(a),
        "Design.export.format": lambda a: d.export(str(tmp / "export"), format=a),
        "Design.export.folder": lambda a: d.export(a),
        "Controller.reset": lambda a: ctrl.reset(a),
        "Controller.call": lambda a: (ctrl.reset([1.0, 0.0]), ctrl(a)),
        "Controller.step": lambda a: (ctrl.reset([1.0, 0.0]), ctrl.step(a)),
        "simulate.design": lambda a: umpc.simulate(a, runs=2, steps=2),
        "simulate.runs": lambda a: umpc.simulate(d, runs=a, steps=2),
        "simulate.steps": lambda a: umpc.simulate(d, runs=2, steps=a),
        "simulate.seed": lambda a: umpc.simulate(d, runs=2, steps=2, seed=a),
        "simulate.plant": lambda a: umpc.simulate(d, runs=2, steps=2, plant=a),
        "simulate.plant_returns": lambda a: umpc.simulate(d, runs=2, steps=2,
                                                          plant=lambda x, u, w, k: a),
        "simulate.plant_vectorized": lambda a: umpc.simulate(
            d, runs=2, steps=2, plant=lambda x, u, w, k: x, plant_vectorized=a),
        "verify_mwps.design": lambda a: umpc.verify_mwps(a, missions=10),
        "verify_mwps.missions": lambda a: umpc.verify_mwps(d, missions=a),
        "verify_mwps.confidence": lambda a: umpc.verify_mwps(d, missions=10, confidence=a),
        "verify_mwps.threshold": lambda a: umpc.verify_mwps(d, missions=10, threshold=a),
        "report": lambda a: umpc.report(a),
        "compare.spec": lambda a: umpc.compare(a, methods=["tube-tvcs"], runs=2, steps=2),
        "compare.methods": lambda a: umpc.compare(spec, methods=a, runs=2, steps=2),
        "export.folder": lambda a: umpc.export(a),
        "export.format": lambda a: umpc.export(str(tmp / "export"), format=a),
        "load_controller": lambda a: umpc.load_controller(a),
        "Box.lower": lambda a: S.Box(a, [1, 1]),
        "Polytope.A": lambda a: S.Polytope(a, [1, 1]),
        "Polytope.b": lambda a: S.Polytope([[1, 0], [0, 1]], a),
        "Polytope.from_vertices": lambda a: S.Polytope.from_vertices(a),
        "Ellipsoid": lambda a: S.Ellipsoid(a),
        "Ball": lambda a: S.Ball(a),
        "support": lambda a: box.support(a),
        "contains": lambda a: box.contains(a),
        "affine_map": lambda a: box.affine_map(a),
        "minkowski_sum": lambda a: box.minkowski_sum(a),
        "scaled": lambda a: box.scaled(a),
        "intersect": lambda a: box.intersect(a),
        "pdiff": lambda a: box.pontryagin_difference(a),
        "subset": lambda a: box.is_subset_of(a),
        "outer_polytope": lambda a: box.outer_polytope(a),
        "max_rpi.A": lambda a: S.max_rpi(a, box, W),
        "max_rpi.X": lambda a: S.max_rpi(np.eye(2) * 0.5, a, W),
        "max_rpi.W": lambda a: S.max_rpi(np.eye(2) * 0.5, box, a),
        "max_rpi.iter": lambda a: S.max_rpi(np.eye(2) * 0.5, box, W, max_iter=a),
        "max_pi.A": lambda a: S.max_pi(a, box),
        "mrpi_outer.A": lambda a: S.mrpi_outer(a, W),
        "mrpi_outer.eps": lambda a: S.mrpi_outer(np.eye(2) * 0.5, W, a),
        "certify_rpi.A": lambda a: S.certify_rpi(a, box),
        "certify_rpi.O": lambda a: S.certify_rpi(np.eye(2) * 0.5, a),
    }
    return calls


NAMES = ["load_spec", "Spec.from_dict", "Spec.from_dict.folder", "design", "design.method",
         "Design.save", "Design.controller", "Design.export.format", "Design.export.folder",
         "Controller.reset", "Controller.call", "Controller.step", "simulate.design",
         "simulate.runs", "simulate.steps", "simulate.seed", "simulate.plant",
         "simulate.plant_returns", "simulate.plant_vectorized", "verify_mwps.design",
         "verify_mwps.missions", "verify_mwps.confidence", "verify_mwps.threshold", "report",
         "compare.spec", "compare.methods", "export.folder", "export.format",
         "load_controller", "Box.lower", "Polytope.A", "Polytope.b", "Polytope.from_vertices",
         "Ellipsoid", "Ball", "support", "contains", "affine_map", "minkowski_sum", "scaled",
         "intersect", "pdiff", "subset", "outer_polytope", "max_rpi.A", "max_rpi.X",
         "max_rpi.W", "max_rpi.iter", "max_pi.A", "mrpi_outer.A", "mrpi_outer.eps",
         "certify_rpi.A", "certify_rpi.O"]


@pytest.mark.parametrize("call", NAMES)
def test_only_umpc_errors_escape_the_api(call: str, table: dict[str, Any], tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # a folder argument "x" is written here
    escaped = []
    for label, value in BAD.items():
        try:
            table[call](value)
        except umpc.errors.UmpcError as exc:
            assert str(exc), (call, label)  # a message, naming the call or the argument
        except BaseException as exc:  # noqa: BLE001 - what the test is about
            escaped.append(f"{label}: {type(exc).__name__}")
    assert not escaped, f"{call} leaks raw exceptions: {escaped}"


def test_the_guard_keeps_the_cause_and_names_the_call() -> None:
    with pytest.raises(umpc.errors.BadInputError, match=r"umpc\.load_spec: invalid argument"
                       ) as e:
        umpc.load_spec(None)
    assert isinstance(e.value.__cause__, TypeError)
    with pytest.raises(umpc.errors.BadInputError, match="nested too deeply"):
        umpc.Spec.from_dict(BAD["deepdict"])
    assert isinstance(umpc.sets.Box([0], [1]), umpc.sets.Polytope)  # classes still classes
    assert np.isclose(umpc.sets.Box([0], [1]).volume(), 1.0)
