"""The LP entry point: textbook answers, statuses, support LPs and the answer checks."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from umpc_cli.core.sets.lp import (
    PolytopeLP,
    _HighsLP,
    _kkt_residuals,
    map_highs_status,
    solve_lp,
)
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES
from umpc_cli.errors import SolverError

# max 3x + 5y  s.t.  x ≤ 4, 2y ≤ 12, 3x + 2y ≤ 18, x, y ≥ 0  →  (2, 6), value 36
# (the Wyndor Glass problem of Hillier & Lieberman).
WYNDOR_A = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 2.0]])
WYNDOR_b = np.array([4.0, 12.0, 18.0])


def test_textbook_lp_maximize() -> None:
    r = solve_lp([3.0, 5.0], WYNDOR_A, WYNDOR_b, lower=[0.0, 0.0], maximize=True)
    assert r.status is SolveStatus.OPTIMAL and r.ok
    np.testing.assert_allclose(r.x, [2.0, 6.0], atol=1e-9)
    assert r.value == pytest.approx(36.0, abs=1e-9)
    # duals (shadow prices) of Wyndor: 0, 3/2, 1
    np.testing.assert_allclose(r.row_dual, [0.0, 1.5, 1.0], atol=1e-9)
    assert max(r.residuals) <= DEFAULT_TOLERANCES.optimality


def test_textbook_lp_minimize_is_the_negated_maximum() -> None:
    r = solve_lp([-3.0, -5.0], sp.csr_matrix(WYNDOR_A), WYNDOR_b, lower=[0.0, 0.0])
    assert r.ok
    assert r.value == pytest.approx(-36.0, abs=1e-9)


def test_equality_constraints_and_bounds() -> None:
    # min x + 2y  s.t.  x + y = 3, 0 ≤ x ≤ 2, y free  →  x = 2, y = 1, value 4
    r = solve_lp([1.0, 2.0], A_eq=[[1.0, 1.0]], b_eq=[3.0], lower=[0.0, -np.inf],
                 upper=[2.0, np.inf])
    assert r.ok
    np.testing.assert_allclose(r.x, [2.0, 1.0], atol=1e-9)
    assert r.value == pytest.approx(4.0)


def test_infeasible() -> None:
    # x ≤ −1 and −x ≤ −1 (x ≥ 1)
    r = solve_lp([1.0], [[1.0], [-1.0]], [-1.0, -1.0])
    assert r.status is SolveStatus.INFEASIBLE
    assert r.x is None and r.value is None and not r.ok


def test_unbounded() -> None:
    r = solve_lp([1.0, 1.0], [[-1.0, 0.0]], [0.0], maximize=True)
    assert r.status is SolveStatus.UNBOUNDED
    assert r.x is None and r.value is None


def test_status_mapping_unknown_is_error() -> None:
    assert map_highs_status("kOptimal") is SolveStatus.OPTIMAL
    assert map_highs_status("kUnboundedOrInfeasible") is SolveStatus.INFEASIBLE_OR_UNBOUNDED
    assert map_highs_status("kIterationLimit") is SolveStatus.MAX_ITER
    assert map_highs_status("kSolveError") is SolveStatus.ERROR
    assert map_highs_status("something new") is SolveStatus.ERROR


def test_polytope_support_of_box_is_closed_form() -> None:
    lo, up = np.array([-1.0, -2.0, 0.5]), np.array([3.0, 1.0, 4.0])
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.concatenate([up, -lo])
    Y = np.random.default_rng(0).normal(size=(40, 3))
    expected = np.maximum(Y * lo, Y * up).sum(axis=1)
    np.testing.assert_allclose(PolytopeLP(A, b).support(Y), expected, rtol=1e-9, atol=1e-9)


def test_polytope_lp_add_rows_and_set_upper() -> None:
    lp = PolytopeLP(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    assert lp.maximize(np.array([1.0, 1.0])).value == pytest.approx(2.0)
    lp.add_rows(np.array([[1.0, 1.0]]), np.array([1.0]))
    assert lp.maximize(np.array([1.0, 1.0])).value == pytest.approx(1.0)
    lp.set_upper(4, np.inf)  # relax the added row again
    assert lp.maximize(np.array([1.0, 1.0])).value == pytest.approx(2.0)
    lp.set_upper(0, 0.25)
    assert lp.maximize(np.array([1.0, 0.0])).value == pytest.approx(0.25)


def test_polytope_support_raises_when_unbounded_or_empty() -> None:
    strip = PolytopeLP(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.ones(2))
    assert strip.maximize(np.array([0.0, 1.0])).status is SolveStatus.UNBOUNDED
    with pytest.raises(SolverError, match="unbounded"):
        strip.support(np.array([[0.0, 1.0]]))
    empty = PolytopeLP(np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0]))
    with pytest.raises(SolverError, match="infeasible"):
        empty.support(np.array([[1.0]]))


def test_polytope_lp_check_rejects_a_tampered_polytope() -> None:
    """The dense check uses its own copy of (A, b): if HiGHS answered for another
    polytope (here b₀ silently changed from 1 to 0.5), the answer is not accepted."""
    lp = PolytopeLP(np.vstack([np.eye(2), -np.eye(2)]), np.ones(4))
    assert lp.maximize(np.array([1.0, 0.0])).ok
    lp._b[0] = 0.5  # what the checker believes, not what HiGHS solves
    lp._b_gap[0] = 0.5
    r = lp.maximize(np.array([1.0, 0.0]))
    assert r.status is SolveStatus.INACCURATE
    assert r.x is None and r.residuals is not None and r.residuals[0] > 0.1
    with pytest.raises(SolverError, match="inaccurate"):
        lp.support(np.array([[1.0, 0.0]]))


def test_polytope_lp_check_rejects_a_tampered_polytope_in_3d() -> None:
    """Same in 3-D, where the answer comes from HiGHS (primal residual of the check)."""
    lp = PolytopeLP(np.vstack([np.eye(3), -np.eye(3)]), np.ones(6))
    assert lp.maximize(np.array([1.0, 0.0, 0.0])).ok
    lp._b[0] = 0.5
    lp._b_gap[0] = 0.5
    r = lp.maximize(np.array([1.0, 0.0, 0.0]))
    # the warm model's stale answer (value 1) fails the check; the fresh LP it is asked
    # again solves the polytope the check holds (value 0.5): never the stale one
    assert r.status is not SolveStatus.OPTIMAL or abs(r.value - 0.5) <= 1e-9, r
    assert r.status is SolveStatus.OPTIMAL or r.x is None


def test_kkt_residuals_reject_tampered_answers() -> None:
    """Residuals of the true Wyndor optimum are ~0; a moved x, wrong duals or a wrong
    objective each push one residual far past the tolerance."""
    c = np.array([3.0, 5.0])
    A = sp.csc_matrix(WYNDOR_A)
    rl, ru = np.full(3, -np.inf), WYNDOR_b
    cl, cu = np.zeros(2), np.full(2, np.inf)
    x, y, z = np.array([2.0, 6.0]), np.array([0.0, 1.5, 1.0]), np.zeros(2)
    tol = DEFAULT_TOLERANCES.optimality
    assert max(_kkt_residuals(c, A, rl, ru, cl, cu, x, y, z, True)) <= 1e-12
    primal, _, _ = _kkt_residuals(c, A, rl, ru, cl, cu, x + [0.5, 0.0], y, z, True)
    assert primal > tol  # infeasible point: 3x + 2y = 19.5 > 18
    _, dual, _ = _kkt_residuals(c, A, rl, ru, cl, cu, x, y + [0.0, 0.1, 0.0], z, True)
    assert dual > tol  # c ≠ Aᵀy + z
    _, _, gap = _kkt_residuals(c, A, rl, ru, cl, cu, np.array([2.0, 5.0]), y, z, True)
    assert gap > tol  # feasible but not optimal: primal 31 vs dual 36


def test_highs_lp_rejects_answer_checked_against_another_cost() -> None:
    """The generic path: if the checker's cost differs from the solved one, the
    stationarity residual rejects the 'optimal' answer."""
    n = 2
    lp = _HighsLP(np.array([3.0, 5.0]), sp.csc_matrix(WYNDOR_A), np.full(3, -np.inf),
                  WYNDOR_b, np.zeros(n), np.full(n, np.inf), True, DEFAULT_TOLERANCES)
    assert lp.solve().ok
    lp.c = np.array([3.0, 6.0])  # tamper with the checker's copy only
    r = lp.solve()
    assert r.status is SolveStatus.INACCURATE and r.x is None


def test_lps_work_after_the_host_process_used_highs() -> None:
    """HiGHS's thread scheduler is process-wide: started by a default-threads solve of the
    host (a notebook, cvxpy), it refuses umpc's one-thread instances unless handled. A
    fresh process, so that the host's solve really comes first."""
    import subprocess
    import sys
    from pathlib import Path

    spec = Path(__file__).resolve().parents[2] / "configs/thesis/ch3_ex1_double_integrator.yaml"
    script = f"""
import highspy, numpy as np
h = highspy.Highs(); h.setOptionValue("output_flag", False)
h.passModel(highspy.HighsLp()); h.run()
from umpc_cli.core.sets.lp import solve_lp
from umpc_cli.core.solvers.highs_qp import HighsQP
from umpc_cli.spec import load_problem
from umpc_cli.core.synthesis.registry import design_function
d = design_function("tube-tvcs")(load_problem({str(spec)!r}))
assert d.ok, [c for c in d.checks if not c.ok]
r = solve_lp(np.array([1.0, 1.0]), A_ub=np.eye(2), b_ub=np.ones(2),
             lower=np.full(2, -2.0), upper=np.full(2, 2.0))
assert r.status.value == "optimal", r.status
qp = HighsQP(np.eye(2), np.zeros((0, 2)), np.eye(2))
a = qp.solve(np.array([1.0, -1.0]), np.zeros(0), np.full(2, -np.inf), np.full(2, 0.5))
assert a.status.value == "optimal", a.status
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("ok")


def test_a_thin_5d_region_gets_its_bounding_box() -> None:
    """Two regions of a 5-D explicit law (tests/solvers' mpc_qp(5, 2, 2), radii 4.6e-4 and
    0.02): the warm-started LPs of their bounding boxes ended 'inaccurate' (dual residual
    6.7e-6) and in a HiGHS 'error', so the law's verification reported an excess of inf and
    refused a correct law; each is now asked again as a fresh LP, and the box is the one a
    fresh LP gives."""
    from pathlib import Path

    data = np.load(Path(__file__).resolve().parents[1] / "data" / "thin_regions_5d.npz")
    E = np.vstack([np.eye(5), -np.eye(5)])
    for k in ("136", "330"):
        A, b = data[f"A{k}"], data[f"b{k}"]
        values, statuses = PolytopeLP(A, b, vertices=False).maximize_many(E)
        assert all(s is SolveStatus.OPTIMAL for s in statuses), (k, statuses)
        fresh = [solve_lp(y, A, b, maximize=True).value for y in E]
        assert np.allclose(values, fresh, rtol=1e-6, atol=1e-6), k  # both within tol
