"""Template outer RPI sets (core/synthesis/template.py) and the implicit X_O of the tube
designs: safe side against the exact sets in 2-D and against Monte Carlo in 3-D."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from umpc_cli.core.sets.basic import Box, reachable_set
from umpc_cli.core.sets.invariant import certify_rpi, mrpi_outer
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.synthesis.template import template_rpi, unit_rows
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
CART = ROOT / "configs" / "examples" / "cart3.yaml"
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
A_K_EX31 = np.array([[1, 1], [0, 1]]) + np.array([[0.5], [1]]) @ np.array([[-0.6609, -1.3261]])


def directions(n: int, count: int, seed: int = 0) -> np.ndarray:
    return unit_rows(np.random.default_rng(seed).standard_normal((count, n)))


def test_template_rpi_2d_contains_the_exact_minimal_rpi_set() -> None:
    W = Box([-0.1, -0.1], [0.1, 0.1])
    F = mrpi_outer(A_K_EX31, W, 1e-6).set
    eta = np.array([[0.0, 0.5], [1.0, 0.0]])
    t = template_rpi(A_K_EX31, W, F, eta, max_facets=12)
    assert t.set.n_facets <= 12
    assert t.margin >= 0 and certify_rpi(A_K_EX31, t.set, W).worst >= 0
    D = directions(2, 720)
    exact = reachable_set(A_K_EX31, W, 200).support(D)  # X_O up to 0.33^200
    assert np.all(t.set.support(D) >= exact - 1e-12)


@settings(max_examples=8, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_template_rpi_random_stable_3d_is_certified_and_outer(seed: int) -> None:
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((3, 3))
    A_K = 0.8 * M / max(abs(np.linalg.eigvals(M)))
    W = Box(-rng.uniform(0.01, 0.1, 3), rng.uniform(0.01, 0.1, 3))
    F = mrpi_outer(A_K, W, 1e-4).set
    t = template_rpi(A_K, W, F, np.zeros((0, 3)), max_facets=40)
    assert t.set.n_facets <= 40 and t.margin >= 0
    D = directions(3, 300, seed)
    assert np.all(t.set.support(D) >= reachable_set(A_K, W, 150).support(D) - 1e-9)


@pytest.fixture(scope="module")
def cart_rigid():  # noqa: ANN201
    problem = load_problem(CART, method="tube-rigid")
    return design_function("tube-rigid")(problem)


def test_cart_rigid_design_bounded_and_certified(cart_rigid) -> None:  # noqa: ANN001
    d = cart_rigid
    assert d.ok
    info = d.sets_info
    assert info["S"]["facets"] == d.sets["S"].n_facets <= 100
    assert info["S"]["certified_margin"] >= 0
    assert info["X_O"]["certified_margin"] >= 0  # every row a support value of F
    tvcs = design_function("tube-tvcs")(load_problem(CART))
    assert d.qp_size["inequalities"] <= 3 * tvcs.qp_size["inequalities"]


def test_cart_rigid_tightening_not_smaller_than_exact_and_monte_carlo(cart_rigid) -> None:  # noqa: ANN001
    d = cart_rigid
    p = d.problem
    A_K = p.A + p.B @ d.K
    eta = d.data["eta"]
    exact = reachable_set(A_K, p.W, 400).support(eta)  # X_O to ~0.88^400
    assert np.all(d.tightening["h_S"] >= exact - 1e-12)
    # Monte Carlo: error trajectories e⁺ = A_K e + w from 0 (vertex w, the worst) stay in S
    rng = np.random.default_rng(1)
    V = p.W.vertices()
    e = np.zeros((2000, 3))
    S = d.sets["S"]
    for _ in range(150):
        e = e @ A_K.T + V[rng.integers(len(V), size=len(e))]
        assert np.all(e @ S.A.T <= S.b + 1e-12)


def test_max_facets_option_reaches_the_design(tmp_path: Path) -> None:
    text = CART.read_text().replace("  method: tube-tvcs\n",
                                    "  method: tube-rigid\n  options: {max_facets: 40}\n")
    spec = tmp_path / "cart.yaml"
    spec.write_text(text)
    problem = load_problem(spec)
    assert problem.options["max_facets"] == 40
    d = design_function("tube-rigid")(problem)
    assert d.sets["S"].n_facets <= 40 and d.ok


def test_ex31_reports_the_epsilon_the_polygon_achieves() -> None:
    problem = load_problem(EX31, method="tube-rigid")
    opts = dict(problem.options, mrpi_epsilon=1e-6)
    d = design_function("tube-rigid")(problem.with_method("tube-rigid", opts))
    info = d.sets_info["S"]
    assert info["epsilon_requested"] == 1e-6
    # merging near-parallel normals loosens the polygon beyond the ε asked (issue #10)
    assert info["epsilon_achieved"] > 1e-6
    D = directions(2, 3600)
    exact = reachable_set(problem.A + problem.B @ d.K, problem.W, 200).support(D)
    excess = (d.sets["S"].support(D) - exact) / np.abs(D).sum(axis=1)
    assert excess.max() <= info["epsilon_achieved"] + 1e-12


CART_G = ROOT / "configs" / "examples" / "cart3_gaussian.yaml"


def test_smpc_ppi_cart_designs_with_default_normals_and_holds_in_monte_carlo() -> None:
    """Issue #10: the default failed ('try more normals'); now adaptive normals, bounded
    by construction; Pr(s_k ∈ R_x) ≥ 1 − ε_x checked by simulating s⁺ = A_K s + w."""
    problem = load_problem(CART_G)
    d = design_function("smpc-ppi")(problem)
    assert d.ok, [c.name for c in d.checks if not c.ok]
    R = d.sets["R_x"]
    assert R.n_facets <= 100
    A_K = problem.A + problem.B @ d.K
    rng = np.random.default_rng(3)
    cov = problem.distribution.cov
    s = np.zeros((4000, 3))
    for _ in range(120):
        s = s @ A_K.T + rng.multivariate_normal(np.zeros(3), cov, size=len(s))
    inside = np.all(s @ R.A.T <= R.b, axis=1).mean()
    assert inside >= 1 - d.info["eps_x"]


def test_smpc_ppi_given_normals_still_exact_and_failure_named(tmp_path: Path) -> None:
    text = CART_G.read_text().replace("  method: smpc-ppi\n", "  method: smpc-ppi\n  normals: 6\n")
    spec = tmp_path / "g.yaml"
    spec.write_text(text)
    problem = load_problem(spec)
    from umpc_cli.errors import AssumptionError

    with pytest.raises(AssumptionError, match="Trodden LP"):
        design_function("smpc-ppi")(problem)


def test_terminal_set_beyond_budget_is_a_scaled_template_inside_the_maximal_pi_set(
        tmp_path: Path) -> None:
    exact = design_function("tube-rigid")(load_problem(CART, method="tube-rigid"))
    assert exact.sets_info["Z_f"]["exact_maximal"]
    assert exact.info["Z_f_iterations"] > 3
    text = CART.read_text().replace(  # the maximal PI iteration is cut short: fallback
        "  method: tube-tvcs\n", "  method: tube-rigid\n  max_iterations: 3\n")
    spec = tmp_path / "cart.yaml"
    spec.write_text(text)
    d = design_function("tube-rigid")(load_problem(spec))
    assert d.ok
    Z = d.sets["Z_f"]
    assert Z.n_facets <= 100 and not d.sets_info["Z_f"]["exact_maximal"]
    p = d.problem
    A_Kf = p.A + p.B @ d.K_f
    assert certify_rpi(A_Kf, Z, None).worst >= -1e-9  # PI
    # inside the maximal PI set of the same problem (computed for this design's S)
    from umpc_cli.core.sets.invariant import max_pi
    from umpc_cli.core.sets.polytope import HPolytope

    Y = d.data["Y"]
    rows = (Y.C + Y.D @ d.K_f) / (1 - d.tightening["h_S"])[:, None]
    Z_max = max_pi(A_Kf, HPolytope(rows, np.ones(len(rows)))).set
    D = directions(3, 500)
    assert np.all(Z.support(D) <= Z_max.support(D) + 1e-9)


def test_too_small_facet_budget_names_max_facets_not_normals(tmp_path: Path) -> None:
    """λ-contractive start too large and the Trodden LP unbounded on the truncated default
    normals: the message names the option that helps (tube-rigid has no ``normals``)."""
    from umpc_cli.errors import AssumptionError

    text = CART.read_text().replace("  method: tube-tvcs\n",
                                    "  method: tube-rigid\n  options: {max_facets: 6}\n")
    spec = tmp_path / "cart.yaml"
    spec.write_text(text)
    with pytest.raises(AssumptionError) as e:
        design_function("tube-rigid")(load_problem(spec))
    assert "controller.options.max_facets" in str(e.value)
    assert "controller.normals" not in str(e.value)


def test_flat_w_template_is_strictly_certified() -> None:
    """w = E d (a force on one channel): facets ⊥ range E have h(W, a) = 0, where scaling
    cannot repair a rounding-level defect; the (I − Λ)⁻¹1 shift must give margin ≥ 0."""
    problem = load_problem(ROOT / "configs" / "examples" / "cart3_force.yaml",
                           method="tube-rigid")
    d = design_function("tube-rigid")(problem)
    assert d.ok
    assert d.sets_info["S"]["certified_margin"] >= 0.0
    assert certify_rpi(problem.A + problem.B @ d.K, d.sets["S"], problem.W).worst >= 0.0


def test_smpc_ppi_terminal_set_beyond_budget_is_a_scaled_ppi_set(tmp_path: Path) -> None:
    """ch. 4's Z_f with a facet budget: when the maximal PI set (4.27) is cut short, θ·R_x
    (K_f = K) is PI by certificate and lies inside the exact maximal PI set."""
    text = CART_G.read_text().replace("  method: smpc-ppi\n",
                                      "  method: smpc-ppi\n  max_iterations: 2\n")
    spec = tmp_path / "g.yaml"
    spec.write_text(text)
    d = design_function("smpc-ppi")(load_problem(spec))
    assert d.ok, [c.name for c in d.checks if not c.ok]
    Z_f, p = d.sets["Z_f"], d.problem
    assert Z_f.n_facets == d.sets["R_x"].n_facets <= 100
    A_Kf = p.A + p.B @ d.K_f
    assert certify_rpi(A_Kf, Z_f, None).worst >= 0.0
    from umpc_cli.core.synthesis.ppi import terminal_set

    Z_max = terminal_set(A_Kf, d.K_f, d.sets["Z"], d.sets["V"]).set
    D = directions(3, 500)
    assert np.all(Z_f.support(D) <= Z_max.support(D) + 1e-9)
