"""Tracking with time-varying cross-sections (issue 20): tube-tvcs and tube-chisci.

Θ_λ is tightened by the limiting cross-section h(F, η_i); Ω_λ is robust PI for
(x, θ)⁺ = A_aug (x, θ) + (w, 0) and enters the online problem shrunk by F_N (g_i). The
checks below recompute those facts independently of the design's own certificate."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.distributions import VerticesOf
from umpc_cli.core.problem import Reference
from umpc_cli.core.sets.lp import PolytopeLP
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.common import support_sums
from umpc_cli.core.synthesis.tracking import LAMBDA
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs" / "examples" / "dc_motor_tracking.yaml"


@pytest.fixture(scope="module", params=["tube-tvcs", "tube-chisci"])
def design(request):  # noqa: ANN001, ANN201
    return make_design(load_problem(MOTOR, method=request.param))


def test_omega_is_robust_invariant_and_in_the_constraints(design) -> None:  # noqa: ANN001
    """Fresh LPs: every facet a of Ω_λ keeps max_Ω aᵀA_aug ξ + h(W, a_x) ≤ b, and every
    stage row (untightened, under the terminal law) stays ≤ 1 over Ω_λ."""
    p, tr = design.problem, design.data["tracking"]
    Om, n = tr.Omega, p.n
    L = tr.ss.M_u - design.K @ tr.ss.M_x
    A_aug = np.block([[p.A + p.B @ design.K, p.B @ L],
                      [np.zeros((tr.ss.dim, n)), np.eye(tr.ss.dim)]])
    lp = PolytopeLP(Om.A, Om.b)
    moving = ~np.all(Om.A[:, :n] == 0, axis=1)  # Θ rows (0, a): aᵀA_aug = a exactly
    assert np.array_equal(Om.A[~moving] @ A_aug, Om.A[~moving])
    reach = (lp.support_upper(Om.A[moving] @ A_aug, what="test")
             + p.W.support(Om.A[moving, :n]))
    assert np.min(Om.b[moving] - reach) >= 0.0
    Y = design.data["Y"]
    stage = np.hstack([Y.C + Y.D @ design.K, Y.D @ L])
    assert np.max(lp.support_upper(stage, what="test")) <= 1.0
    names = {c.name: c for c in design.checks}
    assert names["Omega_t PI for the augmented system (certificate)"].value >= 0


def test_steady_states_are_tightened_by_the_limiting_cross_section(design) -> None:  # noqa: ANN001
    """r = 2.5 against |angle| ≤ 2: the target is λ·2·(1 − h(F, η_angle)), below the
    stationary bound 2λ by the disturbance's limiting tube."""
    tr = design.data["tracking"]
    t = tr.target(np.array([2.5]))
    assert not t.admissible and t.margin >= 0
    row = 0  # state[0]: angle/2 ≤ 1
    hF = float(tr.Theta.b[row] / LAMBDA)  # 1 − h(F, η_0)
    assert 0.9 < hF < 1.0  # tightened, by less than 10 %
    assert t.y_s[0] == pytest.approx(2 * LAMBDA * hF, abs=1e-6)


def test_terminal_tightening_is_the_n_step_reach_of_w(design) -> None:  # noqa: ANN001
    p, tr = design.problem, design.data["tracking"]
    A_K = p.A + p.B @ design.K
    g = support_sums(A_K, p.W, tr.Omega.A[:, :p.n], p.N)[p.N]
    np.testing.assert_allclose(tr.g, g, atol=1e-12)
    assert np.all(tr.g[np.all(tr.Omega.A[:, :p.n] == 0, axis=1)] == 0)  # Θ rows: untouched
    assert np.min(tr.Omega.b - tr.g) > 0


def test_reference_change_under_vertex_draws(design) -> None:  # noqa: ANN001
    """0 → 1 → −0.5 with worst-case draws: no infeasible step, no violation, within 2 %."""
    p = design.problem
    res = run_closed_loop(design, np.zeros(2), steps=200, runs=20, seed=3,
                          disturbance=VerticesOf(p.W.vertices()))
    assert (res.status == 0).all()
    assert (res.x[:, 1:] @ p.X.A.T <= p.X.b).all() and (res.u @ p.U.A.T <= p.U.b).all()
    assert np.abs(res.x[:, 95:100, 0] - 1.0).max() < 0.02
    assert np.abs(res.x[:, 195:, 0] + 0.5).max() < 0.03


def test_inadmissible_reference_converges_to_its_target(design) -> None:  # noqa: ANN001
    """r = 2.5 under vertex draws: the loop goes to the tightened target, stays feasible
    and inside |angle| ≤ 2 (the target's tube touches the limit only through F)."""
    p = design.problem
    d = make_design(replace(p, reference=Reference(np.array([2.5]), (0,))))
    t = d.data["tracking"].target(np.array([2.5]))
    res = run_closed_loop(d, np.zeros(2), steps=120, runs=10, seed=1,
                          disturbance=VerticesOf(p.W.vertices()))
    assert (res.status == 0).all()
    assert (res.x[:, 1:] @ p.X.A.T <= p.X.b).all()
    assert np.abs(res.x[:, -20:, 0] - t.y_s[0]).max() < 0.02


def test_the_offset_cost_moves_the_artificial_steady_state(design) -> None:  # noqa: ANN001
    """Without the θ_r term the loop would rest at θ = 0 (the angle stays at 0): with it,
    the angle reaches r = 1 by step 60."""
    res = run_closed_loop(design, np.zeros(2), steps=60, runs=2, seed=0)
    assert np.abs(res.x[:, -1, 0] - 1.0).max() < 0.02


def test_the_online_terminal_set_grown_by_f_n_stays_in_omega(design) -> None:  # noqa: ANN001
    """The terminal rows the online problem imposes, T = {(x̂_N, θ) : a_i·ξ ≤ h_i}, must
    satisfy T ⊕ (F_N × 0) ⊆ Ω_λ — the step of the recursive-feasibility proof where the
    shifted plan's last state moves by A_Kᴺw (fresh LPs over T, F_N's support exactly)."""
    from umpc_cli.core.controllers.base import build_controller

    p, tr = design.problem, design.data["tracking"]
    ctrl = build_controller(design)
    Om, n = tr.Omega, p.n
    h_T = ctrl.qp.h[-Om.n_facets:]  # the last block: the terminal rows on (x̂_N, θ)
    g = support_sums(p.A + p.B @ design.K, p.W, Om.A[:, :n], p.N)[p.N]
    assert np.all(h_T + g <= Om.b + 1e-12)
