"""``disturbance.input``: w = E d with a flat W = E D, through every method (issue #10)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from umpc_cli.core.distributions import LinearMap
from umpc_cli.core.sets.basic import Box, Ellipsoid, LinearImage, MinkowskiSum, VPolytope
from umpc_cli.core.sets.flat import Zonotope, cover, mrpi_outer_relint
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError, BadInputError, SpecError
from umpc_cli.spec import load_problem

# Double integrator; the disturbance is a force on the velocity only: w = [0, 1]ᵀ d, |d| ≤ 0.1.
BASE: dict[str, Any] = {
    "version": 1,
    "name": "flat",
    "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
    "constraints": {
        "state": {"box": {"lower": [-10, -2], "upper": [10, 2]}},
        "input": {"box": {"lower": [-1], "upper": [1]}},
    },
    "disturbance": {
        "input": [[0], [1]],
        "set": {"box": {"lower": [-0.1], "upper": [0.1]}},
        "distribution": {"type": "uniform"},
    },
    "cost": {"Q": {"eye": 2}, "R": 0.1},
    "horizon": 6,
    "controller": {"method": "tube-tvcs"},
    "simulation": {"x0": [3, 0], "steps": 15, "runs": 20},
}


def spec(**changes: Any) -> dict[str, Any]:
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        *parents, last = path.split("__")
        cur = d
        for p in parents:
            cur = cur.setdefault(p, {})
        if value is None:
            cur.pop(last, None)
        else:
            cur[last] = value
    return d


def load(tmp_path: Path, data: dict[str, Any], **kw: Any):  # noqa: ANN201
    f = tmp_path / "spec.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_problem(f, **kw)


def design(tmp_path: Path, data: dict[str, Any], method: str | None = None):  # noqa: ANN201
    p = load(tmp_path, data, method=method)
    return design_function(p.method)(p)


def test_problem_holds_the_image_and_the_law_of_d(tmp_path):
    p = load(tmp_path, BASE)
    assert isinstance(p.W, LinearImage) and isinstance(p.distribution, LinearMap)
    assert p.q == 1 and p.d_set.dim == 1 and p.d_distribution.dim == 1
    w = p.distribution.sample(np.random.default_rng(0), 500)
    assert w.shape == (500, 2) and np.all(w[:, 0] == 0) and np.abs(w[:, 1]).max() <= 0.1
    np.testing.assert_allclose(p.distribution.cov, [[0, 0], [0, 0.2**2 / 12]])


def test_tightenings_equal_the_hand_computed_ones(tmp_path):
    """f_(k,i) = Σ_{j<k} h(W, (A_Kʲ)ᵀη_i) with W = {0} × [−0.1, 0.1]: 0.1 |(η_iᵀA_Kʲ)₂|."""
    d = design(tmp_path, BASE)
    assert d.ok
    A_K = d.problem.A + d.problem.B @ d.K
    eta = d.data["eta"]
    N = d.problem.N
    f = np.zeros((N, eta.shape[0]))
    M = np.eye(2)
    for k in range(1, N):
        f[k] = f[k - 1] + 0.1 * np.abs((eta @ M)[:, 1])
        M = M @ A_K
    np.testing.assert_allclose(d.tightening["f"], f, rtol=1e-12, atol=1e-15)


def test_flat_W_refused_without_E_and_accepted_with_it(tmp_path):
    flat = spec(disturbance={"set": {"box": {"lower": [0, -0.1], "upper": [0, 0.1]}}})
    with pytest.raises(AssumptionError, match="0 ∈ int W"):
        design(tmp_path, flat)
    d = design(tmp_path, BASE)
    names = [c.name for c in d.checks]
    assert "0 ∈ int D, so 0 ∈ relint W (Assumption 3.1 on d)" in names
    # the same tightenings as the full-dimensional W = {0}×[−0.1, 0.1] (support functions)
    W = Box([0.0, -0.1], [0.0, 0.1])
    np.testing.assert_allclose(d.problem.W.support(d.data["eta"]), W.support(d.data["eta"]))


def test_zonotope_cover_and_its_facets():
    W = LinearImage(np.array([[0.0], [1.0]]), Box([-1.0], [1.0]))
    Z = cover(W, 0.01)
    assert isinstance(Z, Zonotope)
    P = Z.to_hpolytope()
    Y = np.random.default_rng(1).standard_normal((50, 2))
    np.testing.assert_allclose(P.support(Y), Z.support(Y), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Z.support(Y), W.support(Y) + 0.01 * np.abs(Y).sum(axis=1))


@pytest.mark.parametrize("D", [Box([-1.0, -2.0], [1.0, 2.0]),
                               Ellipsoid(np.diag([1.0, 4.0]), np.zeros(2), 0.5),
                               VPolytope(np.array([[1.0, 0], [0, 1], [-1, -1]]))])
def test_every_cover_lies_between_W_and_W_plus_delta_box(D):
    """W ⊆ W⁺ ⊆ W ⊕ δB∞ in 50 random directions, for W = E D flat in ℝ³."""
    E = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 0.2]])
    W = LinearImage(E, D)
    Wp = cover(W, 0.01)
    Y = np.random.default_rng(3).standard_normal((50, 3))
    hW, hP = W.support(Y), Wp.support(Y)
    assert np.all(hP >= hW - 1e-9)
    assert np.all(hP <= hW + 0.01 * np.abs(Y).sum(axis=1) + 1e-9)
    assert Wp.contains_origin_in_interior()


def test_flat_mrpi_is_outer_rpi_and_within_epsilon(tmp_path):
    p = load(tmp_path, BASE)
    d = design(tmp_path, BASE)
    A_K = p.A + p.B @ d.K
    eps = 1e-3
    res = mrpi_outer_relint(A_K, p.W, eps)
    # a long partial sum ⊕_{j<400} A_Kʲ W is inside X_O; the tail is negligible here
    F = MinkowskiSum(tuple(LinearImage(np.linalg.matrix_power(A_K, j), p.W) for j in range(400)))
    Y = np.vstack([np.eye(2), -np.eye(2), np.random.default_rng(2).standard_normal((40, 2))])
    gap = res.set.support(Y) - F.support(Y)
    assert np.all(gap >= -1e-12)  # outer
    ex = np.vstack([np.eye(2), -np.eye(2)])
    assert np.all(res.set.support(ex) - F.support(ex) <= res.epsilon + 1e-12)
    assert 0 < res.epsilon <= eps


def test_rigid_tubes_certify_S_for_a_flat_W(tmp_path):
    for method in ("tube-rigid", "tube-mayne-langson"):
        d = design(tmp_path, BASE, method)
        assert d.ok
        cert = [c for c in d.checks if c.name.startswith("S robustly positively invariant")]
        assert cert and cert[0].ok
        assert 0 < d.info["mrpi_epsilon"] <= 1e-4


def test_simulation_applies_w_equal_E_d(tmp_path):
    d = design(tmp_path, BASE)
    res = run_closed_loop(d, d.problem.x0, runs=5, steps=10, seed=0)
    assert res.w.shape == (5, 10, 2)
    assert np.all(res.w[..., 0] == 0) and 0 < np.abs(res.w[..., 1]).max() <= 0.1


def test_identity_E_gives_the_same_ppi_sets_as_no_E(tmp_path):
    law = {"type": "moments", "mean": [0, 0], "cov": [[0.01, 0], [0, 0.02]],
           "sample_as": {"type": "gaussian", "mean": [0, 0], "cov": [[0.01, 0], [0, 0.02]]}}
    chance = {"method": "smpc-ppi", "chance": {"state_risk": 0.2, "input_risk": 0.2}}
    plain = spec(disturbance={"distribution": law}, controller=chance)
    with_e = spec(disturbance={"input": [[1, 0], [0, 1]], "distribution": law}, controller=chance)
    a, b = design(tmp_path, plain), design(tmp_path, with_e)
    for name in ("R_x", "Z", "V"):
        np.testing.assert_allclose(a.sets[name].b, b.sets[name].b, rtol=1e-9)


def test_ppi_with_a_singular_covariance_uses_chebyshev_on_d(tmp_path):
    """Cov[w] = EΣ_dEᵀ is singular; the confidence set is E·E(Σ_d, μ_d, q/ε), q = 1."""
    law = {"type": "moments", "mean": [0], "cov": [[0.0004]],
           "sample_as": {"type": "gaussian", "mean": [0], "cov": [[0.0004]]}}
    data = spec(disturbance={"input": [[0], [1]], "distribution": law},
                controller={"method": "smpc-ppi", "chance": {"state_risk": 0.2,
                                                             "input_risk": 0.2}})
    d = design(tmp_path, data)
    assert d.ok
    from umpc_cli.core.synthesis.methods.smpc_ppi import confidence_set

    C, om = confidence_set(d.problem, np.zeros(1), np.array([[0.0004]]), 0.2)
    y = np.array([[0.3, 0.7]])
    np.testing.assert_allclose(C.support(y), np.sqrt(1 / 0.2 * 0.0004) * 0.7)
    assert om == 1.0


def test_prs_and_mwps_take_E(tmp_path):
    law = {"type": "truncated_gaussian", "mean": [0], "cov": [[0.0025]]}
    prs = design(tmp_path, spec(disturbance__distribution=law,
                                controller={"method": "smpc-prs"}))
    assert prs.ok and "on d" in prs.info["prs_basis"]
    mw = spec(constraints={"state": {"box": {"lower": [-10, -2], "upper": [10, 2]}}},
              controller={"method": "smpc-mwps", "mission": {"length": 4, "S0": 0.9}},
              disturbance__distribution={"type": "uniform"}, simulation__steps=4)
    d = design(tmp_path, mw)
    res = run_closed_loop(d, d.problem.x0, runs=3, steps=4, seed=0)
    assert np.all(res.w[..., 0] == 0)


def test_mwcc_dp_refuses_E_with_exit_2(tmp_path):
    data = spec(controller={"method": "mwcc-dp", "mission": {"length": 3, "risk": 0.1},
                            "grid": {"states": 11, "inputs": 5}})
    with pytest.raises(BadInputError, match="disturbance.input"):
        design(tmp_path, data)


@pytest.mark.parametrize(("changes", "where", "what"), [
    ({"disturbance__input": [[0, 1]]}, "disturbance.input", "expected 2 rows"),
    ({"disturbance__set": {"box": {"lower": [-1, -1], "upper": [1, 1]}}},
     "disturbance.set.box.lower", "expected 1 entries (q = 1)"),
    ({"disturbance__input": [[0], [0]]}, "disturbance.input", "column 0 of E is zero"),
])
def test_shape_errors_name_the_field(tmp_path, changes, where, what):
    with pytest.raises(SpecError) as e:
        load(tmp_path, spec(**changes))
    msg = str(e.value)
    assert where in msg and what in msg and "line" in msg


def test_vertices_override_is_drawn_on_d(tmp_path):
    p = load(tmp_path, BASE, disturbance="vertices")
    w = p.distribution.sample(np.random.default_rng(0), 50)
    assert set(np.round(w[:, 1], 12)) == {-0.1, 0.1} and np.all(w[:, 0] == 0)


# --- chance-constraint defaults (issue #10, item 5c) -------------------------------------

def _ppi_spec(chance: dict[str, float] | None, law: dict[str, Any]) -> dict[str, Any]:
    ctrl: dict[str, Any] = {"method": "smpc-ppi"}
    if chance is not None:
        ctrl["chance"] = chance
    return spec(controller=ctrl, disturbance__distribution=law)


def test_state_risk_alone_keeps_inputs_hard(tmp_path):
    d = design(tmp_path, _ppi_spec({"state_risk": 0.1}, {"type": "uniform"}))
    assert d.ok
    from umpc_cli.report.documents import design_document

    doc = design_document(d)
    assert doc["chance"] == {"state": {"kind": "chance", "risk": 0.1, "source": "spec"},
                             "input": {"kind": "hard", "source": "default"}}
    # hard: R_u is RPI for every w ∈ W, so V = U ⊖ K R_u holds u ∈ U surely
    assert any(c.name == "R_u RPI for every w ∈ W (hard constraints)" and c.ok for c in d.checks)
    hard_u = d.sets["R_u"]
    soft = design(tmp_path, _ppi_spec({"state_risk": 0.1, "input_risk": 0.1},
                                      {"type": "uniform"}))
    assert not np.allclose(hard_u.b, soft.sets["R_u"].b)
    assert soft.info["chance"]["input"] == {"kind": "chance", "risk": 0.1, "source": "spec"}


def test_no_chance_block_defaults_state_risk_and_hard_inputs(tmp_path):
    d = design(tmp_path, _ppi_spec(None, {"type": "uniform"}))
    assert d.info["chance"] == {"state": {"kind": "chance", "risk": 0.2, "source": "default"},
                                "input": {"kind": "hard", "source": "default"}}


def test_hard_inputs_with_a_gaussian_are_refused_naming_input_risk(tmp_path):
    law = {"type": "gaussian", "mean": [0], "cov": [[0.0004]]}
    with pytest.raises(AssumptionError, match="controller.chance.input_risk") as e:
        design(tmp_path, _ppi_spec({"state_risk": 0.2}, law))
    assert e.value.context["field"] == "controller.chance.input_risk"


def test_prs_refuses_an_input_risk(tmp_path):
    data = spec(controller={"method": "smpc-prs", "chance": {"input_risk": 0.1}})
    # refused by the spec layer, before the design (issue 19: a field prs does not use)
    with pytest.raises(BadInputError, match="does not use controller.chance.input_risk"):
        design(tmp_path, data)
    d = design(tmp_path, spec(controller={"method": "smpc-prs"}))
    assert d.info["chance"]["input"] == {"kind": "hard", "source": "default"}


CART = Path(__file__).resolve().parents[2] / "configs" / "examples" / "cart3_force.yaml"


@pytest.mark.parametrize("method", ["tube-tvcs", "tube-chisci", "tube-rigid",
                                    "tube-mayne-langson", "smpc-prs", "nominal"])
def test_the_cart_with_a_force_disturbance_designs(method):
    p = load_problem(CART, method=method)
    assert np.linalg.matrix_rank(p.E) == 1 and not p.W.contains_origin_in_interior()
    d = design_function(method)(p)
    assert d.ok, [c for c in d.checks if not c.ok]
    if method.startswith("tube"):
        assert 0 < d.info["mrpi_epsilon"] <= 1e-4


@pytest.mark.parametrize("E", [[[0, 0.5], [1, 0]], [[0.5, 0.5], [1, 1]]])
def test_ellipsoidal_d_full_rank_and_flat(tmp_path, E):
    """E invertible: W = E D is the ellipsoid E(EMEᵀ); E of rank 1: flat, via the cover."""
    data = spec(disturbance={"input": E,
                             "set": {"ellipsoid": {"shape": [[0.01, 0], [0, 0.01]]}}})
    d = design(tmp_path, data, "tube-rigid")
    assert d.ok and 0 < d.info["mrpi_epsilon"] <= 1e-4


def test_the_cart_under_smpc_ppi_with_a_singular_covariance():
    p = load_problem(CART.with_name("cart3_force_ppi.yaml"))
    assert np.linalg.matrix_rank(p.distribution.cov) == 1
    d = design_function("smpc-ppi")(p)
    assert d.ok, [c for c in d.checks if not c.ok]
    assert d.info["chance"]["input"] == {"kind": "hard", "source": "default"}
