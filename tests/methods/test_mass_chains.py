"""Issue 26.3: lightly damped mass-spring chains of 6, 8 and 10 states (damping ratios
0.002-0.02, two force inputs, a force disturbance through E) are designed by the template
methods with every check passing. Before: tube-rigid and tube-mayne-langson exit 1 ("no RPI
template set on ≤ 100 normals ... a λ-contractive set has 104 facets") and smpc-ppi exit 3
("Trodden LP for R_x returned error"); now the modal λ-contractive start (a regular polygon
per complex mode of A_K, :func:`umpc_cli.core.synthesis.template.modal_contractive`) gives
a bounded template, certified RPI with margin ≥ 0."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.synthesis.template import modal_budget, modal_contractive
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
CHAINS = {n: ROOT / "configs" / "examples" / f"mass_chain_{n}.yaml" for n in (6, 8, 10)}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["tube-rigid", "tube-mayne-langson", "smpc-ppi"])
@pytest.mark.parametrize("n", [6, 8, 10])
def test_template_methods_design_the_chains(n: int, method: str) -> None:
    design = make_design(load_problem(CHAINS[n], method=method))
    failed = [(c.name, c.detail) for c in design.checks if not c.ok]
    assert failed == []
    for name, info in design.sets_info.items():
        if "certified_margin" in info:
            assert info["certified_margin"] >= 0, name


@pytest.mark.parametrize("n", [6, 10])
def test_the_modal_start_is_contractive(n: int) -> None:
    """Ω of the modal start satisfies A_K Ω ⊆ λΩ by fresh LPs (λ as it claims), and the
    budget it names is the facet count it needs."""
    import scipy.linalg as sl

    p = load_problem(CHAINS[n])
    P = sl.solve_discrete_are(p.A, p.B, p.Q, p.R)
    A_K = p.A - p.B @ np.linalg.solve(p.R + p.B.T @ P @ p.B, p.B.T @ P @ p.A)
    need = modal_budget(A_K)
    assert need is not None
    omega, lam = modal_contractive(A_K, need)
    assert omega.n_facets <= need and lam < 1
    assert modal_contractive(A_K, 2 * n - 1) is None  # too few facets for a bounded set
    h = omega.support(omega.A @ A_K)  # h(A_K Ω, p_i) = h(Ω, A_Kᵀp_i) ≤ λ q_i
    assert np.all(h <= lam * omega.b * (1 + 1e-9)), (h / omega.b).max()


def _chain_loop(n: int):  # noqa: ANN202
    import scipy.linalg as sl

    p = load_problem(CHAINS[n])
    P = sl.solve_discrete_are(p.A, p.B, p.Q, p.R)
    A_K = p.A - p.B @ np.linalg.solve(p.R + p.B.T @ P @ p.B, p.B.T @ P @ p.A)
    return p, A_K


def test_a_budget_too_small_names_the_budget_that_works() -> None:
    from umpc_cli.core.sets.basic import reachable_set
    from umpc_cli.core.sets.invariant import certify_rpi
    from umpc_cli.core.synthesis.template import template_rpi
    from umpc_cli.errors import AssumptionError

    p, A_K = _chain_loop(10)
    F = reachable_set(A_K, p.W, 60)
    rows = np.eye(10)
    with pytest.raises(AssumptionError) as exc:
        template_rpi(A_K, p.W, F, rows, max_facets=40)
    need = 2 * modal_budget(A_K)
    assert f"needs max_facets ≥ {need}" in exc.value.message
    t = template_rpi(A_K, p.W, F, rows, max_facets=need)
    assert t.set.n_facets <= need and t.margin >= 0
    assert certify_rpi(A_K, t.set, p.W).worst >= 0
