"""Tracking with the stochastic MPCs (issue 20): smpc-ppi's nominal MPC for tracking on
Z, V (4.26), Ω_λ in place of Z_f; each stage's chance constraint is kept for every r."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.distributions import VerticesOf
from umpc_cli.core.problem import Reference
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs" / "examples" / "dc_motor_tracking.yaml"


@pytest.fixture(scope="module")
def ppi():  # noqa: ANN201
    return make_design(load_problem(MOTOR, method="smpc-ppi"))


@pytest.fixture(scope="module", params=["smpc-ppi", "smpc-prs"])
def smpc(request):  # noqa: ANN001, ANN201
    return make_design(load_problem(MOTOR, method=request.param))


def test_omega_is_certified_in_the_tightened_sets(ppi) -> None:  # noqa: ANN001
    names = {c.name: c for c in ppi.checks}
    assert names["Omega_t PI for the augmented system (certificate)"].value >= 0
    assert names["Omega_t inside the tightened constraints"].value >= 0
    tr, Z = ppi.data["tracking"], ppi.sets["Z"]
    t = tr.target(np.array([2.5]))  # |angle| ≤ 2: the target sits on λ·Z, not on X
    assert not t.admissible and Z.contains(t.x_s / 0.99 * (1 - 1e-9))
    assert t.y_s[0] < 2.0 * 0.99 * Z.b[np.argmax(Z.A[:, 0])] / 2.0 + 1e-6


def test_reference_change_under_vertex_draws(smpc) -> None:  # noqa: ANN001
    """0 → 1 → −0.5, worst-case draws: 0 infeasible steps, 0 violations (hard inputs: R_u
    is RPI for every w ∈ W), within 2 %."""
    p = smpc.problem
    res = run_closed_loop(smpc, np.zeros(2), steps=200, runs=20, seed=3,
                          disturbance=VerticesOf(p.W.vertices()))
    assert (res.status == 0).all()
    assert (res.x[:, 1:] @ p.X.A.T <= p.X.b).all() and (res.u @ p.U.A.T <= p.U.b).all()
    assert np.abs(res.x[:, 95:100, 0] - 1.0).max() < 0.02
    assert np.abs(res.x[:, 195:, 0] + 0.5).max() < 0.03


@pytest.mark.parametrize("method", ["smpc-ppi", "smpc-prs"])
def test_chance_constraint_at_an_inadmissible_target(tmp_path: Path, method: str) -> None:
    """r beyond the angle limit: the loop rests on the tightened bound, where w pushes x
    towards X's boundary every step. The per-step violation frequency stays ≤ ε_x (plus
    three binomial standard errors of the run count); a wider disturbance makes the
    tightening matter (W × 10)."""
    spec = tmp_path / "wide.yaml"
    spec.write_text(MOTOR.read_text().replace(
        "set: {box: {lower: [-0.002, -0.01], upper: [0.002, 0.01]}}",
        "set: {box: {lower: [-0.02, -0.1], upper: [0.02, 0.1]}}"))
    p = load_problem(spec, method=method)
    d = make_design(replace(p, reference=Reference(np.array([2.5]), (0,))))
    runs, eps = 400, d.info["eps_x"]
    res = run_closed_loop(d, np.zeros(2), steps=80, runs=runs, seed=5)
    assert (res.status == 0).all()
    freq = (res.x[:, 1:] @ p.X.A.T > p.X.b).any(axis=2).mean(axis=0)
    assert freq.max() <= eps + 3 * np.sqrt(eps * (1 - eps) / runs), freq.max()
    assert np.abs(res.x[:, -20:, 0].mean() - d.data["tracking"].target(
        np.array([2.5])).y_s[0]) < 0.05


def test_prs_omega_is_robust_invariant_in_the_first_step_chance_set() -> None:
    """smpc-prs: fresh LPs — Ω_λ's facets keep their margin under A_aug and w ∈ W, and
    every row of X_1 of (x, θ) holds over Ω_λ; Θ is tightened by the limits of α and β."""
    from umpc_cli.core.sets.lp import PolytopeLP

    d = make_design(load_problem(MOTOR, method="smpc-prs"))
    p, tr = d.problem, d.data["tracking"]
    n, Om = p.n, tr.Omega
    L = tr.ss.M_u - d.K @ tr.ss.M_x
    A_aug = np.block([[p.A + p.B @ d.K, p.B @ L], [np.zeros((1, n)), np.eye(1)]])
    moving = ~np.all(Om.A[:, :n] == 0, axis=1)
    lp = PolytopeLP(Om.A, Om.b)
    reach = lp.support_upper(Om.A[moving] @ A_aug, what="test") + p.W.support(Om.A[moving, :n])
    assert np.min(Om.b[moving] - reach) >= 0
    h_R = d.tightening["h_R_p"]
    rows = np.hstack([p.X.A @ (p.A + p.B @ d.K), p.X.A @ p.B @ L])
    assert np.all(lp.support_upper(rows, what="test") <= p.X.b - h_R)
    t = tr.target(np.array([2.5]))
    assert t.y_s[0] < 0.99 * (2.0 - h_R[0])  # tighter than the first-step set alone


def test_prs_online_terminal_set_grown_by_f_n_stays_in_omega() -> None:
    """As for the time-varying tubes: smpc-prs's terminal rows h_T with T ⊕ (F_N × 0) ⊆ Ω_λ."""
    from umpc_cli.core.controllers.base import build_controller
    from umpc_cli.core.synthesis.common import support_sums

    d = make_design(load_problem(MOTOR, method="smpc-prs"))
    p, Om = d.problem, d.data["tracking"].Omega
    h_T = build_controller(d).qp.h[-Om.n_facets:]
    g = support_sums(p.A + p.B @ d.K, p.W, Om.A[:, :p.n], p.N)[p.N]
    assert np.all(h_T + g <= Om.b + 1e-12) and g.max() > 0
