"""Fields × methods: a spec field the chosen method does not use is exit 2, naming the field,
the method and the methods that use it (issue 19, item 4). The enumeration below walks
every field of the spec's models, so a new field that is in neither the table of
:mod:`umpc_cli.spec.fields` nor the plant fields every method uses fails here."""

from __future__ import annotations

import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from umpc_cli.cli.app import main
from umpc_cli.spec.fields import FIELD_USERS, unused_fields, users_of
from umpc_cli.spec.models import METHODS, Spec

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"

EVERY_METHOD = ("version", "name", "system", "constraints", "disturbance.input",
                "disturbance.input_c",
                "disturbance.set", "disturbance.distribution", "cost.Q", "cost.R", "horizon",
                "controller.method", "simulation", "names", "units", "outputs")
"""Fields that describe the plant, its constraints and disturbance, the weights, the runs
and the labels: every method reads them."""
BLOCKS = ("disturbance", "cost", "feedback", "controller", "controller.options")
"""Blocks whose own keys are checked one by one."""


def _models(annotation: object) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for a in typing.get_args(annotation) for m in _models(a)]


def _paths(model: type[BaseModel], prefix: str = "", depth: int = 0) -> list[str]:
    out = []
    for name, f in model.model_fields.items():
        path = f"{prefix}{name}"
        out.append(path)
        if depth < 4:
            for sub in _models(f.annotation):
                out += _paths(sub, f"{path}.", depth + 1)
    return out


def test_every_field_is_in_the_table_or_used_by_every_method() -> None:
    missing = [p for p in _paths(Spec) if users_of(p) is None and p not in BLOCKS
               and not any(p == e or p.startswith(f"{e}.") for e in EVERY_METHOD)]
    assert not missing, f"enter these fields in umpc_cli.spec.fields.FIELD_USERS: {missing}"
    for path, users in FIELD_USERS.items():
        assert path in _paths(Spec), path
        assert set(users) <= set(METHODS), path


BASE = {"version": 1, "name": "t", "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
        "constraints": {"state": {"box": {"lower": [-5, -5], "upper": [5, 5]}}},
        "cost": {"Q": {"eye": 2}, "R": 1}, "horizon": 5}
VALUES: dict[str, object] = {
    "constraints.output": {"box": {"lower": [-1, -1], "upper": [1, 1]}},
    "constraints.mixed": {"C": [[1, 0]], "D": [[1]], "b": [2.0]},
    "constraints.input_rate": {"box": {"lower": [-1], "upper": [1]}}, "cost.R_delta": 1.0,
    "simulation.u_prev": [0.0],
    "cost.x_ref": [1, 0], "cost.P": [[1, 0], [0, 1]], "feedback.K": [[-0.5, -1]],
    "feedback.K_f": [[-0.5, -1]], "disturbance.set_probability": 0.9,
    "controller.chance": {}, "controller.chance.state_risk": 0.1,
    "controller.chance.input_risk": 0.1, "controller.normals": 12,
    "controller.mission": {"length": 4}, "controller.mission.length": 4,
    "controller.mission.risk": 0.1,
    "controller.mission.S0": 0.9, "controller.mission.gamma": 0.99,
    "controller.mission.beta": 1e-6, "controller.mission.sample_bound": "thesis",
    "controller.mission.d_k": "inputs", "controller.mission.estimate_samples": 10,
    "controller.mission.pools": "fixed", "controller.mission.pool_batch": 10,
    "controller.mission.max_samples": 10, "controller.grid": {"states": 11, "inputs": 3},
    "controller.mrpi_epsilon": 1e-3, "controller.max_iterations": 50,
    "controller.options.max_facets": 20,
    "reference": {"r": [1, 0]}, "simulation.reference": [{"step": 0, "r": [1, 0]}],
    "measurement": {"C": [[1, 0]]}, "feedback.L": [[1.0], [0.3]],
    "feedback.offset_free": {"disturbance_model": "input"},
}


def _with(path: str, method: str) -> Spec:
    import copy

    d = copy.deepcopy(BASE)
    d["controller"] = {"method": method}
    d["disturbance"] = {"set": {"box": {"lower": [-0.1, -0.1], "upper": [0.1, 0.1]}}}
    *head, last = path.split(".")
    node = d
    for k in head:
        node = node.setdefault(k, {})
    node[last] = VALUES[path]
    if head[:2] == ["controller", "mission"]:
        node.setdefault("length", 4)  # required in a mission block
    return Spec.model_validate(d)


@pytest.mark.parametrize("path", sorted(FIELD_USERS))
@pytest.mark.parametrize("method", METHODS)
def test_fields_times_methods(path: str, method: str) -> None:
    assert set(VALUES) == set(FIELD_USERS)
    issues = unused_fields(_with(path, method), method)
    if method in FIELD_USERS[path]:
        assert issues == []
    else:  # reported once, at the outermost block the method does not use
        parts = path.split(".")
        where = next(q for q in (".".join(parts[:i]) for i in range(1, len(parts) + 1))
                     if q in FIELD_USERS and method not in FIELD_USERS[q])
        assert [p for p, _ in issues] == [where]
        msg = issues[0][1]
        assert method in msg and where in msg and ", ".join(FIELD_USERS[where]) in msg


def test_a_default_is_not_a_given_field() -> None:
    spec = Spec.model_validate({**BASE, "controller": {"method": "nominal"}})
    assert unused_fields(spec, "nominal") == []  # mrpi_epsilon, max_iterations: defaults


def test_x_ref_with_tube_tvcs_is_exit_2(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    spec = tmp_path / "ex31_xref.yaml"
    spec.write_text(EX31.read_text().replace("  P: lqr\n", "  P: lqr\n  x_ref: [1, 0]\n"))
    for cmd in ("validate", "design", "simulate"):
        assert main([cmd, str(spec), "-o", str(tmp_path / "o")] if cmd != "validate"
                    else [cmd, str(spec)]) == 2
        err = capsys.readouterr().err
        assert "cost.x_ref" in err and "tube-tvcs" in err and "mwcc-dp" in err, err
        assert "reference: {r: [...], outputs: [...]}" in err, err  # the migration
        assert "line" in err  # positioned like every spec error


def test_a_method_override_is_checked_too(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    # Ex. 3.1 gives mrpi_epsilon, which smpc-mwps does not use
    assert main(["validate", str(EX31), "--method", "smpc-mwps"]) == 2
    err = capsys.readouterr().err
    assert "controller.mrpi_epsilon" in err and "(--method)" in err
    assert main(["validate", str(EX31), "--method", "tube-rigid"]) == 0
