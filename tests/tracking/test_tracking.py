"""Setpoint tracking (issue 20): target calculation, Ω_λ certificate, closed loop."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.problem import Reference
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.synthesis.tracking import LAMBDA
from umpc_cli.pipeline.stages import make_design
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs" / "examples" / "dc_motor_tracking.yaml"


@pytest.fixture(scope="module", params=["tube-rigid", "tube-mayne-langson", "nominal"])
def design(request):  # noqa: ANN001, ANN201
    return make_design(load_problem(MOTOR, method=request.param))


def test_steady_states_span_the_angle(design) -> None:  # noqa: ANN001
    ss = design.data["tracking"].ss
    p = design.problem
    M = np.vstack([ss.M_x, ss.M_u])
    assert M.shape == (3, 1)
    assert np.allclose(np.hstack([p.A - np.eye(2), p.B]) @ M, 0, atol=1e-12)
    assert abs(abs(ss.N[0, 0]) - 1) < 1e-12  # angle = θ up to sign, speed = u = 0


def test_admissible_target_is_r(design) -> None:  # noqa: ANN001
    t = design.data["tracking"].target(np.array([1.0]))
    assert t.admissible and t.margin >= 0
    assert abs(t.y_s[0] - 1.0) < 1e-6 and np.allclose(t.x_s, [1.0, 0], atol=1e-6)
    assert abs(t.u_s[0]) < 1e-9


def test_inadmissible_target_is_the_closest_admissible(design) -> None:  # noqa: ANN001
    tr = design.data["tracking"]
    t = tr.target(np.array([2.5]))  # |angle| ≤ 2: outside
    assert not t.admissible and t.margin >= 0
    # the closest λ-admissible angle: λ (2 − tightening of the angle row) · …
    i = 0  # row state[0] is angle ≤ 2, normalized to angle/2 ≤ 1
    bound = 2 * LAMBDA * (1 - tr.tight[i])
    assert abs(t.y_s[0] - bound) < 1e-6, (t.y_s, bound)
    assert t.distance == pytest.approx(2.5 - bound, abs=1e-6)


def test_omega_is_certified(design) -> None:  # noqa: ANN001
    names = {c.name: c for c in design.checks}
    pi = names["Omega_t PI for the augmented system (certificate)"]
    inside = names["Omega_t inside the tightened constraints"]
    assert pi.ok and pi.value >= 0 and inside.ok and inside.value >= 0
    # the margin is the per-step room δ = 2·containment of max_rpi, not a tolerance
    assert pi.value < 10 * 2 * design.problem.tolerances.containment
    assert design.sets["Omega_t"].dim == design.problem.n + 1


def test_reference_change_keeps_feasibility_and_constraints(design) -> None:  # noqa: ANN001
    from umpc_cli.core.distributions import VerticesOf

    p = design.problem
    res = run_closed_loop(design, np.zeros(2), steps=200, runs=30, seed=3,
                          disturbance=VerticesOf(p.W.vertices()))
    assert (res.status == 0).all()
    assert (res.x[:, :, :] @ p.X.A.T <= p.X.b).all()
    assert (res.u @ p.U.A.T <= p.U.b).all()
    assert np.abs(res.x[:, 95:100, 0] - 1.0).max() < 0.02  # within 2 % of the step 0 → 1
    assert np.abs(res.x[:, 195:, 0] + 0.5).max() < 0.03  # 2 % of the step 1 → −0.5


def test_inadmissible_reference_converges_to_the_target(design) -> None:  # noqa: ANN001
    p = design.problem
    ref = Reference(np.array([2.5]), (0,))
    d = make_design(replace(p, reference=ref))
    t = d.data["tracking"].target(np.array([2.5]))
    res = run_closed_loop(d, np.zeros(2), steps=150, runs=5, seed=0)
    assert (res.status == 0).all()
    assert np.abs(res.x[:, -1, 0] - t.y_s[0]).max() < 0.02
    assert (res.x[:, :, 0] <= 2.0).all()


def test_regulation_is_unchanged_without_a_reference() -> None:
    p = replace(load_problem(MOTOR), reference=None)
    d = make_design(p)
    assert "tracking" not in d.data and "Omega_t" not in d.sets


@pytest.mark.parametrize("which", ["pi_margin", "containment"])
@pytest.mark.parametrize("method", ["tube-rigid", "nominal"])
def test_omega_a_hair_short_is_refused(method: str, which: str,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Ω_λ's certificate 1e-9 short (PI margin or containment) must refuse the design:
    the checks passed on margins ≥ −1e-6 without any test noticing."""
    from umpc_cli.core.synthesis import tracking
    from umpc_cli.errors import AssumptionError

    real = tracking.tracking_set

    def short(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        return replace(real(*args, **kwargs), **{which: -1e-9})

    monkeypatch.setattr(tracking, "tracking_set", short)
    with pytest.raises(AssumptionError, match="Omega_t"):
        make_design(load_problem(MOTOR, method=method))


def test_omega_costs_a_few_lps(lp_count: list[int]) -> None:
    """Ω_λ of the motor (nominal: 18 facets, 5 iterations) from the iteration's own answers:
    mirrored rows answered by their pair's LP, rows kept on a witness point, facets found by
    rays through the LPs' optimizers, certified by the iteration's multipliers — 12 LPs
    where the plain iteration and fresh certificate took 75 (design time, issue 20)."""
    from umpc_cli.core.synthesis.tracking import design_tracking

    p = load_problem(MOTOR, method="nominal")
    d = make_design(p)
    lp_count[0] = 0  # the LPs of Ω_λ only
    tr = design_tracking(p, d.data["Y"], np.zeros(d.data["Y"].n_rows), d.K, d.P)
    assert tr.Omega.n_facets == 18 and all(c.ok for c in tr.checks)
    assert lp_count[0] <= 12, lp_count[0]
