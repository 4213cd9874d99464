"""Models and semantic checks: strict numbers, shapes, shorthands, every issue at once, and
the bad-spec corpus of ``tests/data/bad_specs``."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from umpc_cli.errors import BadInputError, SpecError
from umpc_cli.spec import Spec, load_problem, load_spec, spec_json_schema
from umpc_cli.spec.matrices import matrix_of, vector_of
from umpc_cli.spec.models import METHODS
from umpc_cli.spec.yaml_io import parse_yaml

DATA = Path(__file__).parent.parent / "data"
BASE: dict[str, Any] = {
    "version": 1,
    "name": "t",
    "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
    "constraints": {
        "state": {"box": {"lower": [-10, -10], "upper": [10, 10]}},
        "input": {"box": {"lower": [-1], "upper": [1]}},
    },
    "disturbance": {"set": {"box": {"lower": [-0.1, -0.1], "upper": [0.1, 0.1]}}},
    "cost": {"Q": [[1, 0], [0, 1]], "R": [[0.01]]},
    "horizon": 5,
    "controller": {"method": "tube-tvcs"},
}


class _Quoting(yaml.SafeDumper):
    """Quotes every string: PyYAML (YAML 1.1) would write the string '1e-3' plain, which
    a YAML 1.2 reader takes as a number."""


_Quoting.add_representer(str, lambda d, s: d.represent_scalar("tag:yaml.org,2002:str", s, '"'))


def dump(data: dict[str, Any]) -> str:
    return yaml.dump(data, Dumper=_Quoting, sort_keys=False)


def write(tmp_path: Path, data: dict[str, Any] | str) -> Path:
    f = tmp_path / "spec.yaml"
    f.write_text(data if isinstance(data, str) else dump(data))
    return f


def variant(**changes: Any) -> dict[str, Any]:
    """BASE with dotted-path changes (value ``None`` deletes the key)."""
    d = copy.deepcopy(BASE)
    for path, v in changes.items():
        *parents, last = path.split("__")
        cur = d
        for p in parents:
            cur = cur.setdefault(p, {})
        if v is None:
            cur.pop(last, None)
        else:
            cur[last] = v
    return d


def issues(tmp_path: Path, data: dict[str, Any] | str) -> list[tuple[str, str]]:
    with pytest.raises(SpecError) as e:
        load_spec(write(tmp_path, data))
    return [(i.path, i.message) for i in e.value.issues]


def test_base_is_valid(tmp_path: Path) -> None:
    spec = load_spec(write(tmp_path, BASE))
    assert isinstance(spec, Spec) and spec.cost.P == "lqr" and spec.feedback.K == "lqr"
    with pytest.raises(Exception, match="frozen"):
        spec.horizon = 3  # type: ignore[misc]


@pytest.mark.parametrize("good", sorted(p.name for p in (DATA / "good_specs").glob("*.yaml")))
def test_good_specs_validate(good: str) -> None:
    assert load_spec(DATA / "good_specs" / good).version == 1


def test_unknown_key_with_did_you_mean(tmp_path: Path) -> None:
    got = issues(tmp_path, variant(controller={"method": "nominal", "mrpi_epsilom": 1e-3}))
    assert got == [
        ("controller.mrpi_epsilom", "unknown key 'mrpi_epsilom' (did you mean 'mrpi_epsilon'?)")
    ]


def test_ragged_matrix(tmp_path: Path) -> None:
    got = issues(tmp_path, variant(system__A=[[1, 1], [0, 1, 2]]))
    assert got == [
        ("system.A", "must be a 2-D rectangular array; row 2 has 3 entries, row 1 has 2")
    ]


def test_flat_list_is_not_a_matrix(tmp_path: Path) -> None:
    ((path, msg),) = issues(tmp_path, variant(system__B=[0.5, 1]))
    assert path == "system.B" and "flat list" in msg


@pytest.mark.parametrize(
    ("change", "path", "fragment"),
    [
        ({"system__B": [[0.5], [1], [2]]}, "system.B", "expected 2 rows (A is 2×2), got 3"),
        ({"system__A": [[1, 1, 0], [0, 1, 0]]}, "system.A", "must be square, got 2×3"),
        ({"cost__Q": [[1]]}, "cost.Q", "expected 2 rows"),
        ({"cost__R": [[1, 0], [0, 1]]}, "cost.R", "expected 1 rows"),
        ({"cost__P": [[1, 0]]}, "cost.P", "expected 2 rows"),
        ({"cost__x_ref": [1, 2, 3]}, "cost.x_ref", "expected 2 entries"),
        ({"feedback": {"K": [[1], [2]]}}, "feedback.K", "expected 1 rows"),
        ({"feedback": {"K_f": [[1, 2, 3]]}}, "feedback.K_f", "expected 2 columns"),
        ({"simulation": {"x0": [1, 2, 3]}}, "simulation.x0", "expected 2 entries (n = 2), got 3"),
        (
            {"constraints__input": {"box": {"lower": [-1, -1], "upper": [1, 1]}}},
            "constraints.input.box.lower",
            "expected 1 entries (m = 1)",
        ),
        (
            {"disturbance__set": {"ball": {"norm": 2, "radius": 1, "center": [0]}}},
            "disturbance.set.ball.center",
            "expected 2 entries",
        ),
        (
            {"constraints__mixed": {"C": [[1, 0]], "D": [[1, 1]], "b": [1]}},
            "constraints.mixed.D",
            "expected 1 columns",
        ),
        (
            {
                "disturbance__distribution": {
                    "type": "gaussian",
                    "mean": [0],
                    "cov": [[1, 0], [0, 1]],
                }
            },
            "disturbance.distribution.mean",
            "expected 2 entries",
        ),
        (
            {"controller": {"method": "tube-rigid", "options": {"max_facets": 3}}},
            "controller.options.max_facets",
            "must be ≥ 2n = 4 (n = 2)",
        ),
    ],
)
def test_shapes(tmp_path: Path, change: dict[str, Any], path: str, fragment: str) -> None:
    got = issues(tmp_path, variant(**change))
    assert any(p == path and fragment in m for p, m in got), got


def test_nan_rejected_inf_only_in_constraint_bounds(tmp_path: Path) -> None:
    text = dump(BASE)
    good = text.replace("- -10\n", "- -.inf\n", 1)
    assert "-.inf" in good
    X = load_problem(write(tmp_path, good)).X
    assert X is not None and X.n_facets == 3
    ((p, m),) = issues(tmp_path, variant(cost__R=[[float("nan")]]))
    assert p == "cost.R" and "NaN" in m
    ((p, m),) = issues(tmp_path, variant(cost__R=[[float("inf")]]))
    assert p == "cost.R" and "infinite" in m
    ((p, m),) = issues(tmp_path, variant(horizon=float("nan")))
    assert p == "horizon"
    W_inf = {"box": {"lower": [-0.1, -float("inf")], "upper": [0.1, 0.1]}}
    ((p, m),) = issues(tmp_path, variant(disturbance__set=W_inf))
    assert p == "disturbance.set.box.lower[1]" and "bounded" in m


@pytest.mark.parametrize(
    ("change", "path"),
    [
        ({"horizon": True}, "horizon"),
        ({"horizon": 5.0}, "horizon"),
        ({"horizon": "no"}, "horizon"),
        ({"cost__R": [[True]]}, "cost.R"),
        ({"cost__R": "1e-3"}, "cost.R"),
        ({"controller__mrpi_epsilon": "1e-3"}, "controller.mrpi_epsilon"),
        ({"controller__normals": 2}, "controller.normals"),
        ({"controller__chance": {"state_risk": 1.0}}, "controller.chance.state_risk"),
        ({"simulation": {"seed": -1}}, "simulation.seed"),
        ({"name": "Has Spaces"}, "name"),
        ({"version": None}, "version"),
    ],
)
def test_strict_values(tmp_path: Path, change: dict[str, Any], path: str) -> None:
    assert [p for p, _ in issues(tmp_path, variant(**change))] == [path]


def test_no_is_rejected_where_a_number_is_expected(tmp_path: Path) -> None:
    text = dump(BASE).replace('"horizon": 5', '"horizon": no')
    assert issues(tmp_path, text) == [("horizon", "expected an integer, got string 'no'")]


def test_every_model_issue_at_once(tmp_path: Path) -> None:
    got = issues(tmp_path, variant(name="Bad Name", cost__R="x", horizon=0))
    assert sorted(p for p, _ in got) == ["cost.R", "horizon", "name"]


def test_every_semantic_issue_at_once(tmp_path: Path) -> None:
    got = issues(
        tmp_path, variant(cost__Q=[[1, 2], [0, 1]], cost__R=[[-1]], simulation={"x0": [0]})
    )
    assert sorted(p for p, _ in got) == ["cost.Q", "cost.R", "simulation.x0"]


def test_issues_carry_positions(tmp_path: Path) -> None:
    f = write(tmp_path, variant(system__B=[[0.5], [1], [2]]))
    with pytest.raises(SpecError) as e:
        load_spec(f)
    (i,) = e.value.issues
    line = f.read_text().splitlines()[i.line - 1]
    assert line.strip() == '"B":'  # a block sequence: reported at its key
    assert f"system.B (line {i.line}, col {i.column})" in str(e.value)


def test_symmetry_and_definiteness(tmp_path: Path) -> None:
    ((p, m),) = issues(tmp_path, variant(cost__Q=[[1, 1], [0, 1]]))
    assert p == "cost.Q" and f"= {np.sqrt(2):.3g}" in m
    ((p, m),) = issues(tmp_path, variant(cost__R=[[0]]))
    assert p == "cost.R" and "positive definite" in m
    cov = [[1, 2], [2, 1]]
    d = {"type": "gaussian", "mean": [0, 0], "cov": cov}
    ((p, m),) = issues(tmp_path, variant(disturbance__distribution=d))
    assert p == "disturbance.distribution.cov" and "semidefinite (min eigenvalue -1)" in m


@pytest.mark.parametrize(
    ("constraint", "path"),
    [
        ({"box": {"lower": [0, -1], "upper": [1, 1]}}, "constraints.state.box.lower[0]"),
        ({"polytope": {"A": [[1, 0], [0, 1]], "b": [1, 0]}}, "constraints.state.polytope.b[1]"),
        ({"ball": {"norm": "inf", "radius": 1, "center": [1, 0]}}, "constraints.state.ball.center"),
        ({"ball": {"norm": 2, "radius": 1}}, "constraints.state.ball.norm"),
        ({"vertices": [[1, 1], [2, 1], [1, 2]]}, "constraints.state.vertices"),
        ({"box": {"lower": [-1, -1]}}, "constraints.state.box.upper"),
        (
            {"box": {"lower": [-1, -1], "upper": [1, 1]}, "ball": {"norm": 1, "radius": 1}},
            "constraints.state",
        ),
    ],
)
def test_constraint_sets(tmp_path: Path, constraint: dict[str, Any], path: str) -> None:
    got = issues(tmp_path, variant(constraints__state=constraint))
    assert [p for p, _ in got] == [path]


def test_constraints_need_a_group(tmp_path: Path) -> None:
    assert [p for p, _ in issues(tmp_path, variant(constraints={}))] == ["constraints"]


@pytest.mark.parametrize(
    ("dist", "W", "path"),
    [
        ({"type": "uniform"}, None, "disturbance.distribution.type"),
        ({"type": "vertices"}, {"ball": {"norm": 2, "radius": 1}}, "disturbance.distribution.type"),
        (
            {"type": "truncated_gaussian", "mean": [0, 0], "cov": {"eye": 2}},
            None,
            "disturbance.distribution.type",
        ),
        (
            {"type": "moments", "mean": [0, 0], "sample_as": {"type": "uniform"}},
            "keep",
            "disturbance.distribution.cov",
        ),
        (
            {
                "type": "moments",
                "mean": [0, 0],
                "cov": {"eye": 2},
                "sample_as": {"type": "moments"},
            },
            "keep",
            "disturbance.distribution.sample_as.type",
        ),
        ({"type": "samples", "file": "w.csv"}, "keep", "disturbance.distribution.file"),
        ({"type": "gausian"}, "keep", "disturbance.distribution.type"),
    ],
)
def test_distributions(tmp_path: Path, dist: dict[str, Any], W: Any, path: str) -> None:
    d = variant(disturbance__distribution=dist)
    if W != "keep":
        d["disturbance"]["set"] = W
        if W is None:
            del d["disturbance"]["set"]
    got = issues(tmp_path, d)
    assert [p for p, _ in got] == [path], got


def test_unbounded_polytope_disturbance(tmp_path: Path) -> None:
    W = {"polytope": {"A": [[1, 0], [0, 1]], "b": [1, 1]}}
    ((p, m),) = issues(tmp_path, variant(disturbance__set=W))
    assert p == "disturbance.set.polytope" and "bounded" in m


def test_continuous_system_with_discrete_keys(tmp_path: Path) -> None:
    sys = {"Ac": [[0, 1], [0, 0]], "Bc": [[0], [1]], "dt": 0.1, "discretization": "foh", "A": 1}
    got = dict(issues(tmp_path, variant(system=sys)))
    assert set(got) == {"system.discretization", "system.A"}
    assert "euler, zoh" in got["system.discretization"]


def test_method_list_and_did_you_mean(tmp_path: Path) -> None:
    for method in METHODS:
        load_spec(write(tmp_path, variant(controller={"method": method})))
    ((p, m),) = issues(tmp_path, variant(controller={"method": "smpc-mpws"}))
    assert p == "controller.method" and "did you mean 'smpc-mwps'" in m


# --- matrix shorthands --------------------------------------------------------------------


def test_shorthands_expand() -> None:
    assert matrix_of(2.5) == ((2.5,),)
    assert matrix_of({"eye": 2, "scale": 3}) == ((3.0, 0.0), (0.0, 3.0))
    assert matrix_of({"eye": 3}) == tuple(tuple(float(i == j) for j in range(3)) for i in range(3))
    assert matrix_of({"diag": [1, 2]}) == ((1.0, 0.0), (0.0, 2.0))
    assert matrix_of([[1, 2], [3, 4]]) == ((1.0, 2.0), (3.0, 4.0))
    assert vector_of([1, 2]) == (1.0, 2.0)
    assert vector_of(3) == (3.0,)
    assert vector_of([[1], [2]]) == (1.0, 2.0)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ({"eye": 0}, "positive integer"),
        ({"eye": True}, "positive integer"),
        ({"diag": []}, "empty"),
        ({"ones": 2}, "unknown matrix shorthand"),
        ([], "nonempty"),
        ([[]], "row 1 is empty"),
        ([[1], 2], "row 2 is not a list"),
        ([[1, "x"]], "entry [0][1]: expected a number, got string 'x'"),
        ([[1, "-inf"]], "write .inf or -.inf"),
        (True, "boolean true"),
    ],
)
def test_bad_matrices(value: Any, fragment: str) -> None:
    with pytest.raises(Exception) as e:  # noqa: PT011 - PydanticCustomError
        matrix_of(value)
    assert fragment in str(e.value)


def test_shorthands_in_a_spec(tmp_path: Path) -> None:
    text = dump(variant(cost={"Q": {"diag": [2, 3]}, "R": 0.5}))
    spec = load_spec(write(tmp_path, text))
    assert spec.cost.Q == ((2.0, 0.0), (0.0, 3.0)) and spec.cost.R == ((0.5,),)


# --- JSON schema --------------------------------------------------------------------------


def test_schema_accepts_good_specs_and_rejects_unknown_keys() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = spec_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    v = jsonschema.Draft202012Validator(schema)
    for f in sorted((DATA / "good_specs").glob("*.yaml")):
        data = parse_yaml(f.read_text()).data
        assert not list(v.iter_errors(data)), f.name
    assert list(v.iter_errors(variant(horizn=3)))
    assert list(v.iter_errors(variant(controller={"method": "tube"})))


# --- bad-spec corpus ----------------------------------------------------------------------

EXPECTED: dict[str, dict[str, Any]] = yaml.safe_load(
    (DATA / "bad_specs" / "expected.yaml").read_text()
)


def test_corpus_is_complete() -> None:
    assert set(EXPECTED) == {p.name for p in (DATA / "bad_specs").glob("*.yaml")} - {
        "expected.yaml"
    }


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_spec_corpus(name: str) -> None:
    case = EXPECTED[name]
    with pytest.raises(BadInputError) as e:
        load_problem(DATA / "bad_specs" / name)
    assert int(e.value.exit_code) == case["exit"]
    for fragment in case["contains"]:
        assert fragment in str(e.value), (fragment, str(e.value))


def test_union_branches_give_one_issue(tmp_path: Path) -> None:
    d = variant(controller={"method": "mwcc-dp", "grid": {"states": 1.5, "inputs": 3}})
    assert issues(tmp_path, d) == [
        ("controller.grid.states", "expected an integer or a list, got 1.5")
    ]
    d = variant(controller={"method": "mwcc-dp", "grid": {"states": [401, 1], "inputs": 3}})
    assert [p for p, _ in issues(tmp_path, d)] == ["controller.grid.states[1]"]
