"""Spec → core Problem: discretization, sets, distributions, options, overrides, summary."""

from __future__ import annotations

import copy
import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from umpc_cli.core.distributions import (
    Empirical,
    Gaussian,
    Moments,
    TruncatedGaussian,
    UniformOnSet,
    VerticesOf,
)
from umpc_cli.core.sets.basic import Box, Ellipsoid, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import BadInputError, SpecError
from umpc_cli.spec import load_problem, problem_summary
from umpc_cli.spec.to_problem import discretize

GOOD = Path(__file__).parent.parent / "data" / "good_specs"
BASE: dict[str, Any] = {
    "version": 1,
    "name": "t",
    "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
    "constraints": {
        "state": {"box": {"lower": [-10, -10], "upper": [10, 10]}},
        "input": {"box": {"lower": [-1], "upper": [1]}},
    },
    "disturbance": {"set": {"box": {"lower": [-0.1, -0.2], "upper": [0.1, 0.2]}}},
    "cost": {"Q": [[1, 0], [0, 1]], "R": [[0.01]]},
    "horizon": 5,
    "controller": {"method": "tube-tvcs"},
}


def problem_of(tmp_path: Path, data: dict[str, Any], **overrides: Any):  # noqa: ANN201
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_problem(f, **overrides)


def with_(path: str, value: Any) -> dict[str, Any]:
    d = copy.deepcopy(BASE)
    *parents, last = path.split(".")
    cur = d
    for p in parents:
        cur = cur.setdefault(p, {})
    cur[last] = value
    return d


# --- discretization -----------------------------------------------------------------------


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.floats(min_value=1e-3, max_value=5.0))
def test_zoh_double_integrator_matches_hand_values(dt: float) -> None:
    A, B = discretize(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), dt, "zoh")
    np.testing.assert_allclose(A, [[1, dt], [0, 1]], atol=1e-12)
    np.testing.assert_allclose(B, [[dt**2 / 2], [dt]], rtol=1e-12, atol=1e-15)


def test_zoh_scalar_and_euler() -> None:
    a, b, dt = -2.0, 3.0, 0.25
    A, B = discretize(np.array([[a]]), np.array([[b]]), dt, "zoh")
    assert A[0, 0] == pytest.approx(np.exp(a * dt), rel=1e-13)
    assert B[0, 0] == pytest.approx((np.exp(a * dt) - 1) / a * b, rel=1e-13)
    A, B = discretize(np.array([[a]]), np.array([[b]]), dt, "euler")
    assert A[0, 0] == 1 + dt * a and B[0, 0] == dt * b


def test_good_specs_discretize() -> None:
    euler = load_problem(GOOD / "continuous_euler.yaml")
    np.testing.assert_allclose(euler.A, [[1, 0.1], [0, 1]])
    np.testing.assert_allclose(euler.B, [[0], [0.1]])
    zoh = load_problem(GOOD / "continuous_zoh.yaml")
    np.testing.assert_allclose(zoh.A, [[1, 0.5], [0, 1]], atol=1e-14)
    np.testing.assert_allclose(zoh.B, [[0.125], [0.5]], atol=1e-14)


# --- every good spec converts -------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(p.name for p in GOOD.glob("*.yaml")))
def test_good_specs_convert(name: str) -> None:
    f = GOOD / name
    p = load_problem(f)
    assert p.spec_sha256 == hashlib.sha256(f.read_bytes()).hexdigest()
    assert p.A.shape == (p.n, p.n) and p.B.shape == (p.n, p.m)
    sc = p.stage_constraints()
    assert sc.C.shape == (sc.n_rows, p.n) and sc.n_rows > 0
    if p.distribution is not None:
        w = p.distribution.sample(np.random.default_rng(0), 7)
        assert w.shape == (7, p.n) and np.all(np.isfinite(w))
    labels = dict(problem_summary(p))
    assert labels["method"] == p.method and labels["horizon"] == str(p.N)
    assert "spectral radius" in labels["eigenvalues of A"]


def test_distribution_kinds_of_the_good_specs() -> None:
    kinds = {
        "discrete.yaml": UniformOnSet,
        "continuous_euler.yaml": TruncatedGaussian,
        "continuous_zoh.yaml": VerticesOf,
        "sets_and_laws.yaml": Moments,
        "samples.yaml": Empirical,
        "gaussian.yaml": Gaussian,
    }
    for name, cls in kinds.items():
        assert type(load_problem(GOOD / name).distribution) is cls, name
    m = load_problem(GOOD / "sets_and_laws.yaml").distribution
    assert isinstance(m.sample_as, UniformOnSet) and isinstance(m.sample_as.support, Ellipsoid)
    assert load_problem(GOOD / "samples.yaml").distribution.data.shape == (50, 2)


# --- sets ---------------------------------------------------------------------------------


def test_box_drops_infinite_bounds(tmp_path: Path) -> None:
    box = {"box": {"lower": [-float("inf"), -5], "upper": [3, float("inf")]}}
    X = problem_of(tmp_path, with_("constraints.state", box)).X
    assert isinstance(X, HPolytope)
    np.testing.assert_array_equal(X.A, [[1, 0], [0, -1]])
    np.testing.assert_array_equal(X.b, [3, 5])


def test_all_infinite_box_means_no_constraint(tmp_path: Path) -> None:
    inf = float("inf")
    box = {"box": {"lower": [-inf, -inf], "upper": [inf, inf]}}
    assert problem_of(tmp_path, with_("constraints.state", box)).X is None


@pytest.mark.parametrize(
    ("S", "inside", "outside"),
    [
        ({"ball": {"norm": "inf", "radius": 2, "center": [0.5, 0]}}, [2.4, -2], [2.6, 0]),
        ({"ball": {"norm": 1, "radius": 2}}, [1, 0.9], [1, 1.1]),
        ({"vertices": [[-1, -1], [2, -1], [-1, 2]]}, [0.4, 0.4], [0.6, 0.6]),
        ({"polytope": {"A": [[1, 1], [-1, 0], [0, -1]], "b": [1, 1, 1]}}, [0.4, 0.4], [0.6, 0.6]),
    ],
)
def test_constraint_sets_to_hpolytope(tmp_path: Path, S: Any, inside: list, outside: list) -> None:
    X = problem_of(tmp_path, with_("constraints.state", S)).X
    assert isinstance(X, HPolytope)
    assert X.contains(np.array(inside)) and not X.contains(np.array(outside))


@pytest.mark.parametrize(
    ("S", "cls"),
    [
        ({"box": {"lower": [-1, -1], "upper": [1, 1]}}, Box),
        ({"ball": {"norm": 2, "radius": 0.5}}, NormBall),
        ({"ellipsoid": {"shape": {"diag": [1, 4]}, "radius": 0.1}}, Ellipsoid),
        ({"polytope": {"A": [[1, 0], [-1, 0], [0, 1], [0, -1]], "b": [1, 1, 1, 1]}}, HPolytope),
        ({"vertices": [[1, 0], [-1, 0], [0, 1]]}, VPolytope),
    ],
)
def test_disturbance_sets(tmp_path: Path, S: Any, cls: type) -> None:
    p = problem_of(tmp_path, with_("disturbance.set", S))
    assert type(p.W) is cls and p.W.dim == 2
    assert isinstance(p.distribution, UniformOnSet) and p.distribution.support is p.W


def test_ball_defaults(tmp_path: Path) -> None:
    W = problem_of(tmp_path, with_("disturbance.set", {"ball": {"norm": "inf", "radius": 3}})).W
    assert isinstance(W, NormBall) and np.isinf(W.p) and np.array_equal(W.center, [0, 0])


def test_vertices_of_each_polytopic_w(tmp_path: Path) -> None:
    for S, count in [
        ({"box": {"lower": [-1, -1], "upper": [1, 1]}}, 4),
        ({"ball": {"norm": 1, "radius": 1}}, 4),
        ({"polytope": {"A": [[1, 1], [-1, 0], [0, -1]], "b": [1, 0, 0]}}, 3),
    ]:
        d = with_("disturbance.set", S)
        d["disturbance"]["distribution"] = {"type": "vertices"}
        D = problem_of(tmp_path, d).distribution
        assert isinstance(D, VerticesOf) and D.V.shape == (count, 2)


# --- problem fields -----------------------------------------------------------------------


def test_fields_and_options(tmp_path: Path) -> None:
    d = copy.deepcopy(BASE)
    d["cost"].update(P=[[2, 0], [0, 2]])
    d["feedback"] = {"K": [[-0.5, -1]]}
    d["controller"] = {"method": "smpc-ppi", "chance": {"state_risk": 0.2}, "normals": 66}
    d["simulation"] = {"x0": [1, 2], "steps": 7, "runs": 9, "seed": 4}
    p = problem_of(tmp_path, d)
    np.testing.assert_array_equal(p.P, 2 * np.eye(2))
    np.testing.assert_array_equal(p.K, [[-0.5, -1]])
    assert p.K_f is None and p.N == 5 and p.method == "smpc-ppi"
    assert dict(p.options) == {
        "chance": {"state_risk": 0.2},
        "normals": 66,
        "mrpi_epsilon": 1e-4,
        "max_iterations": 200,
    }
    assert (p.steps, p.runs, p.seed) == (7, 9, 4) and np.array_equal(p.x0, [1, 2])
    assert p.x_ref is None
    d["cost"]["x_ref"] = [0.8, 0]  # read by mwcc-dp only (issue 19: refused elsewhere)
    d["controller"] = {"method": "mwcc-dp", "mission": {"length": 4, "risk": 0.1}}
    d["feedback"] = {}
    np.testing.assert_array_equal(problem_of(tmp_path, d).x_ref, [0.8, 0])


def test_mixed_constraints(tmp_path: Path) -> None:
    d = with_("constraints.mixed", {"C": [[1, 0]], "D": [[2]], "b": [4]})
    p = problem_of(tmp_path, d)
    C, D, b = p.mixed
    assert C.shape == (1, 2) and D.shape == (1, 1) and b.tolist() == [4]
    sc = p.stage_constraints()
    assert sc.labels[-1] == "mixed[0]" and np.allclose(sc.D[-1], [0.5])


# --- overrides ----------------------------------------------------------------------------


def test_overrides(tmp_path: Path) -> None:
    p = problem_of(tmp_path, BASE, method="tube-rigid", runs=3, steps=4, seed=5, horizon=6)
    assert (p.method, p.runs, p.steps, p.seed, p.N) == ("tube-rigid", 3, 4, 5, 6)


def test_disturbance_vertices_override(tmp_path: Path) -> None:
    D = problem_of(tmp_path, BASE, disturbance="vertices").distribution
    assert isinstance(D, VerticesOf)
    assert {tuple(v) for v in D.V} == {(-0.1, -0.2), (-0.1, 0.2), (0.1, -0.2), (0.1, 0.2)}


def test_disturbance_gaussian_overrides(tmp_path: Path) -> None:
    G = problem_of(tmp_path, BASE, disturbance="gaussian").distribution
    assert isinstance(G, Gaussian)  # moments of the uniform law on the box
    np.testing.assert_allclose(np.diag(G.sigma), [0.2**2 / 12, 0.4**2 / 12])
    T = problem_of(tmp_path, BASE, disturbance="truncated_gaussian").distribution
    assert isinstance(T, TruncatedGaussian) and isinstance(T.support, Box)
    M = problem_of(tmp_path, BASE, disturbance="moments").distribution
    assert isinstance(M, Moments) and isinstance(M.sample_as, UniformOnSet)


@pytest.mark.parametrize(
    ("kw", "flag"),
    [
        ({"method": "tube"}, "--method"),
        ({"disturbance": "laplace"}, "--disturbance"),
        ({"disturbance": "samples"}, "--disturbance"),
        ({"runs": 0}, "--runs"),
        ({"steps": -1}, "--steps"),
        ({"seed": -1}, "--seed"),
        ({"horizon": 0}, "--horizon"),
        ({"runs": True}, "--runs"),
    ],
)
def test_bad_overrides(tmp_path: Path, kw: dict[str, Any], flag: str) -> None:
    with pytest.raises(BadInputError, match=flag):
        problem_of(tmp_path, BASE, **kw)


def test_disturbance_override_needs_a_set(tmp_path: Path) -> None:
    d = copy.deepcopy(BASE)
    d["disturbance"] = {
        "distribution": {"type": "gaussian", "mean": [0, 0], "cov": [[1, 0], [0, 1]]}
    }
    for kind in ("vertices", "uniform", "truncated_gaussian"):
        with pytest.raises(BadInputError, match=f"--disturbance {kind} needs disturbance.set"):
            problem_of(tmp_path, d, disturbance=kind)
    assert isinstance(problem_of(tmp_path, d, disturbance="moments").distribution, Moments)


def test_disturbance_vertices_needs_a_polytope(tmp_path: Path) -> None:
    d = with_("disturbance.set", {"ball": {"norm": 2, "radius": 1}})
    with pytest.raises(BadInputError, match="--disturbance vertices"):
        problem_of(tmp_path, d, disturbance="vertices")


def test_bad_samples_file(tmp_path: Path) -> None:
    np.save(tmp_path / "w.npy", np.zeros((5, 3)))
    d = with_("disturbance.distribution", {"type": "samples", "file": "w.npy"})
    with pytest.raises(
        SpecError, match=r"disturbance.distribution.file \(line \d+.*\(samples, 2\)"
    ):
        problem_of(tmp_path, d)
    np.save(tmp_path / "w.npy", np.full((5, 2), np.nan))
    with pytest.raises(SpecError, match="NaN"):
        problem_of(tmp_path, d)
