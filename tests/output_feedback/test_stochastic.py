"""Stochastic output feedback (issue 21 item 4): smpc-ppi bounds the stacked error
ξ = (e, x̂ − z) of ξ⁺ = Φ ξ + Γ ω by its PPI sets, smpc-prs takes the last step's A e + w
(e ∈ E robust, w by its law) and the robust rest on the x̂-system (W̄ = L(CE ⊕ V)).
configs/examples/ex31_{ppi,prs}_output_feedback.yaml: Ex. 3.1 with y = x₁ + v."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

import umpc
from umpc_cli.cli.app import main
from umpc_cli.core.output_feedback import stacked_error
from umpc_cli.spec import load_problem

from .test_spec import write

EXAMPLES = Path(__file__).resolve().parents[2] / "configs" / "examples"
PPI_OF = EXAMPLES / "ex31_ppi_output_feedback.yaml"
PRS_OF = EXAMPLES / "ex31_prs_output_feedback.yaml"


def test_the_stacked_error_is_the_closed_loop_of_observer_and_law() -> None:
    """One step of plant, observer and u = v̄ + K(x̂ − z), nominal z⁺ = Az + Bv̄, against
    ξ⁺ = Φξ + Γ(w, v) and x − z = M_x ξ, u − v̄ = M_u ξ (random numbers, no design)."""
    p = load_problem(PPI_OF)
    rng = np.random.default_rng(1)
    K, L = rng.normal(size=(1, 2)), rng.normal(size=(2, 1))
    S = stacked_error(p, K, L)
    A, B, C = p.A, p.B, p.measurement.C
    for _ in range(5):
        x, xh, z = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
        vbar, w, v = rng.normal(size=1), rng.normal(size=2), rng.normal(size=1)
        u = vbar + K @ (xh - z)
        x1 = A @ x + B @ u + w
        xh1 = A @ xh + B @ u + L @ (C @ x + v - C @ xh)
        z1 = A @ z + B @ vbar
        xi = np.concatenate([x - xh, xh - z])
        np.testing.assert_allclose(S.Phi @ xi + S.Gamma @ np.concatenate([w, v]),
                                   np.concatenate([x1 - xh1, xh1 - z1]), atol=1e-12)
        np.testing.assert_allclose(S.M_x @ xi, x - z, atol=1e-12)
        np.testing.assert_allclose(S.M_u @ xi, u - vbar, atol=1e-12)
    Sig = S.covariance(np.eye(3), None)
    np.testing.assert_allclose(Sig, S.Phi @ Sig @ S.Phi.T + S.Gamma @ S.Gamma.T, atol=1e-10)


@pytest.fixture(scope="module")
def ppi_run() -> tuple[umpc.Design, umpc.Simulation]:
    d = umpc.design(PPI_OF)
    return d, umpc.simulate(d, runs=2000, steps=20, seed=3)


def test_ppi_tightens_by_the_true_state_covariance(ppi_run, tmp_path: Path  # noqa: ANN001
                                                   ) -> None:
    """Prop. 4.2: the Chebyshev ellipsoid of x_k − z_k lies in M_x R_x, so the tightening
    h_x = h(R_x, M_xᵀf) is at least μᵀf + √(r fᵀΣf/ε) with Σ the covariance of x − z
    measured in the closed loop (r = dim ω = 3). Dropping e from ξ makes it fail."""
    d, sim = ppi_run
    assert d.ok and sim.verdict["ok"]
    X = d.core.problem.plant.X
    D = sim.x[:, 19] - sim.z[:, 19]
    Sig = np.cov(D.T)
    r, eps = d.core.info["stacked_error"]["chebyshev_dimension"], 0.2
    need = X.A @ D.mean(axis=0) + np.sqrt(r * np.einsum("ij,jk,ik->i", X.A, Sig, X.A) / eps)
    h_x = np.asarray(d.core.tightening["h_x"])
    assert np.all(h_x >= 0.97 * need), (h_x, need)  # 2000 runs: the sample std ±3 %
    # the estimation error is a real part of it: the full-state tightening falls short
    full = umpc.design(full_state(PPI_OF, tmp_path))
    assert np.any(np.asarray(full.core.tightening["h_x"]) < 0.8 * need)


def full_state(path: Path, tmp_path: Path) -> Path:
    """The same spec with the state measured (no ``measurement``)."""
    d = yaml.safe_load(path.read_text())
    del d["measurement"]
    return write(tmp_path, d, "full.yaml")


def test_ppi_closed_loop_follows_the_stacked_recursion(ppi_run) -> None:  # noqa: ANN001
    d, sim = ppi_run
    checks = {c["name"]: c for c in sim.summary["closed_loop_checks"]}
    c = next(v for k, v in checks.items() if "stacked" in k)
    assert c["ok"] and c["value"] <= 5.0, c
    assert max(sim.summary["state_violation_rate"]) <= 0.2
    assert max(sim.summary["input_violation_rate"]) <= 0.2
    info = d.core.info["stacked_error"]
    cov_e = np.asarray(info["stationary_cov_e"])
    e = sim.x[:, -1] - sim.xhat[:, -1]
    np.testing.assert_allclose(np.diag(np.cov(e.T)), np.diag(cov_e), rtol=0.15)


@pytest.mark.parametrize("drop", ["x_minus_z", "w_into_e"])
def test_dropping_e_from_the_stacked_error_is_caught(monkeypatch, drop: str  # noqa: ANN001
                                                     ) -> None:
    """The bite: the true-state error read without e (``x − z = x̂ − z``: M_x = [0 I]),
    or e not driven by w (Γ's block w → e zeroed): the closed loop's check of the
    recursion against the true x fails, and with it the run's verdict (here the PPI set's
    own conservatism keeps the tightening above the Chebyshev bound of test above)."""
    import umpc_cli.core.output_feedback as of

    real = of.stacked_error

    def without_e(base, K, L):  # noqa: ANN001, ANN202
        S = real(base, K, L)
        n = base.n
        if drop == "x_minus_z":
            M_x = S.M_x.copy()
            M_x[:, :n] = 0.0
            return replace(S, M_x=M_x)
        G = S.Gamma.copy()
        G[:n, :n] = 0.0
        return replace(S, Gamma=G)

    monkeypatch.setattr(of, "stacked_error", without_e)
    d = umpc.design(PPI_OF)
    sim = umpc.simulate(d, runs=2000, steps=20, seed=3)
    c = next(c for c in sim.summary["closed_loop_checks"] if "stacked" in c["name"])
    assert not c["ok"] and c["value"] > 5.0 and not sim.verdict["ok"]


def prs_worst_case(tmp_path: Path) -> Path:
    d = yaml.safe_load(PRS_OF.read_text())
    d["disturbance"]["distribution"] = {"type": "vertices"}
    d["measurement"]["noise"]["distribution"] = {"type": "vertices"}
    return write(tmp_path, d)


def test_prs_keeps_the_true_state_and_the_hard_inputs(tmp_path: Path,
                                                      monkeypatch) -> None:  # noqa: ANN001
    """Vertex w and v: R_p = W (the vertex law's Chebyshev set is larger than W), so the
    design is robust: 0 true-state and 0 input violations while x₂ rides its bound 2,
    e never leaves E. Without the one-step term h(AE, f) the true velocity crosses it."""
    import umpc_cli.core.synthesis.output_feedback as sof

    spec = prs_worst_case(tmp_path)

    def run() -> umpc.Simulation:
        return umpc.simulate(umpc.design(spec), runs=100, steps=30, disturbance="vertices")

    sim = run()
    assert max(sim.summary["state_violation_rate"]) == 0
    assert max(sim.summary["input_violation_rate"]) == 0
    assert sim.summary["estimation"]["error_outside"] == 0
    assert sim.x[:, :, 1].max() > 1.8  # the bound is active
    real = sof.lift

    def no_one_step_term(base, L, E, **kw):  # noqa: ANN001, ANN202
        p = real(base, L, E, **kw)
        lift = p.output_feedback
        return replace(p, output_feedback=replace(
            lift, hE={k: 0 * v for k, v in lift.hE.items()}))

    monkeypatch.setattr(sof, "lift", no_one_step_term)
    assert max(run().summary["state_violation_rate"]) > 0.05


def test_prs_design_json_and_cli(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert main(["simulate", str(PRS_OF), "-o", str(out), "--runs", "50", "--steps", "20",
                 "--quiet"]) == 0
    assert main(["design", str(PRS_OF), "-o", str(out), "--quiet"]) == 0
    doc = json.loads((out / "design.json").read_text())
    of = doc["output_feedback"]
    assert "Pr(x_{k+1} in X" in of["guarantee"] and "E" in of
    A = np.array(doc["system"]["A"])
    X_A = np.array(yaml.safe_load(PRS_OF.read_text())["constraints"]["state"]["polytope"]["A"],
                   dtype=float)
    E_A, E_b = np.array(of["E"]["A"]), np.array(of["E"]["b"])
    assert np.all(E_b > 0)
    from scipy.optimize import linprog

    # the one-step term h(AE, f) = max_{e ∈ E} fᵀA e, by an LP of the test's own
    h = [-linprog(-(f @ A), A_ub=E_A, b_ub=E_b, bounds=(None, None)).fun for f in X_A]
    np.testing.assert_allclose(of["tightening"]["state"], h, rtol=1e-6, atol=1e-9)
    sim = json.loads((out / "simulation.json").read_text())
    assert sim["estimation"]["error_outside"] == 0


def test_ppi_hard_inputs_with_gaussian_noise_are_refused(tmp_path: Path) -> None:
    d = yaml.safe_load(PPI_OF.read_text())
    d["controller"]["chance"] = {"state_risk": 0.2}
    spec = write(tmp_path, d)
    with pytest.raises(umpc.errors.AssumptionError, match="input_risk"):
        umpc.design(spec)


@pytest.mark.parametrize("method", ["smpc-mwps", "mwcc-dp"])
def test_mwps_and_dp_still_refuse_measurement(tmp_path: Path, method: str,
                                              capsys) -> None:  # noqa: ANN001
    assert main(["validate", str(PPI_OF), "--method", method]) == 2
    err = capsys.readouterr().err
    assert "measurement" in err and "smpc-ppi" in err


@pytest.mark.parametrize(("runs", "steps"), [(50, 1), (1, 20)])
def test_ppi_output_feedback_at_one_step_or_one_run(runs: int, steps: int,
                                                    tmp_path: Path) -> None:
    """The stacked-recursion check with no step after ξ₀ (it crashed: UnboundLocalError,
    exit 3) or one run (no spread: the variance's z-score was 1e300, exit 1): the mean is
    still tested, the variance is not, and the run's verdict stands (exit 0)."""
    out = tmp_path / "o"
    assert main(["simulate", str(PPI_OF), "--runs", str(runs), "--steps", str(steps), "-o",
                 str(out), "--quiet"]) == 0
    doc = json.loads((out / "simulation.json").read_text(encoding="utf-8"))
    [check] = [c for c in doc["closed_loop_checks"] if "stacked" in c["name"]]
    assert check["ok"] and "variance is not tested" in check["detail"]
