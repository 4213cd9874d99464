"""``import umpc``: the same results as the CLI, specs from mappings and python-control
systems, the controller's interface and the error hierarchy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import umpc
import umpc_cli.errors
from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"


def ex31_dict() -> dict:
    return {
        "version": 1, "name": "ch3-ex1-double-integrator",
        "system": {"A": np.array([[1.0, 1.0], [0.0, 1.0]]), "B": np.array([[0.5], [1.0]])},
        "constraints": {
            "state": {"polytope": {"A": np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [0, 1]]),
                                   "b": np.array([100, 100, 100, 100, 2])}},
            "input": {"box": {"lower": [-1], "upper": [1]}}},
        "disturbance": {"set": {"box": {"lower": np.full(2, -0.1), "upper": np.full(2, 0.1)}},
                        "distribution": {"type": "uniform"}},
        "cost": {"Q": np.eye(2), "R": np.float64(0.01), "P": "lqr"},
        "feedback": {"K": "lqr"}, "horizon": 10,
        "controller": {"method": "tube-tvcs", "mrpi_epsilon": 1e-4},
        "simulation": {"x0": np.array([48.5, -8.4]), "steps": 20, "runs": 1000, "seed": 0},
    }


@pytest.fixture(scope="module")
def ex31() -> umpc.Design:
    return umpc.design(umpc.load_spec(EX31))


def test_public_names() -> None:
    assert set(umpc.__all__) >= {"load_spec", "Spec", "design", "Design", "simulate",
                                 "verify_mwps", "report", "errors", "sets"}
    for name in umpc.__all__:
        assert getattr(umpc, name) is not None
    assert set(umpc.sets.__all__) >= {"Box", "Polytope", "Ellipsoid", "Ball", "max_rpi",
                                      "max_pi", "mrpi_outer", "certify_rpi"}


def test_errors_are_the_cli_hierarchy() -> None:
    for name in umpc.errors.__all__:
        assert getattr(umpc.errors, name) is getattr(umpc_cli.errors, name)
    assert umpc.errors.BadInputError.exit_code == 2
    assert umpc.errors.AssumptionError.exit_code == 1
    assert umpc.errors.NotConvergedError.exit_code == 3


def test_design_matches_the_cli(ex31: umpc.Design, tmp_path: Path) -> None:
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 0
    cli = json.loads((tmp_path / "design.json").read_text(encoding="utf-8"))
    api = json.loads(ex31.to_json())
    for key in ("K", "P", "sets", "tightening", "qp_size", "spec_sha256", "checks"):
        assert api[key] == cli[key], key
    saved = ex31.save(tmp_path / "api")
    assert json.loads(saved.read_text(encoding="utf-8"))["K"] == cli["K"]


def test_simulate_matches_the_cli(ex31: umpc.Design, tmp_path: Path) -> None:
    assert main(["simulate", str(EX31), "-o", str(tmp_path), "--runs", "300", "--steps", "15",
                 "--seed", "4", "--quiet"]) == 0
    npz = np.load(tmp_path / "trajectories.npz")
    doc = json.loads((tmp_path / "simulation.json").read_text(encoding="utf-8"))
    sim = umpc.simulate(ex31, runs=300, steps=15, seed=4)
    np.testing.assert_array_equal(sim.w, npz["w"])
    np.testing.assert_allclose(sim.u, npz["u"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.x, npz["x"], rtol=0, atol=1e-9)
    for key in ("runs", "steps", "seed", "mission_success_rate", "entry_step",
                "state_violation_rate"):
        assert sim.summary[key] == doc[key], key


def test_from_dict_with_arrays_equals_yaml(ex31: umpc.Design) -> None:
    d = umpc.design(umpc.Spec.from_dict(ex31_dict()))
    np.testing.assert_array_equal(d.K, ex31.K)
    np.testing.assert_array_equal(d.sets["X_f"].A, ex31.sets["X_f"].A)
    assert d.ok and d.method == "tube-tvcs"


def test_method_override(ex31: umpc.Design) -> None:
    d = umpc.design(umpc.load_spec(EX31), method="tube-rigid")
    assert d.method == "tube-rigid" and "S" in d.sets and "Z_f" in d.sets
    with pytest.raises(umpc.errors.BadInputError, match="unknown method"):
        umpc.design(EX31, method="tube-nope")


def test_python_control_state_space(ex31: umpc.Design) -> None:
    control = pytest.importorskip("control")
    spec = ex31_dict()
    spec["system"] = control.ss([[1.0, 1.0], [0.0, 1.0]], [[0.5], [1.0]], np.eye(2),
                                np.zeros((2, 1)), dt=1.0)
    d = umpc.design(umpc.Spec.from_dict(spec))
    np.testing.assert_array_equal(d.K, ex31.K)
    spec["system"] = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2),
                                np.zeros((2, 1)))
    with pytest.raises(umpc.errors.BadInputError, match="continuous-time"):
        umpc.Spec.from_dict(spec)


def test_bad_dict_lists_every_issue() -> None:
    d = ex31_dict()
    d["system"]["B"] = np.ones((3, 1))
    d["horizon"] = 0
    with pytest.raises(umpc.errors.SpecError) as info:
        umpc.Spec.from_dict(d)
    paths = {i.path for i in info.value.issues}
    assert "horizon" in paths and any(p.startswith("system") for p in paths)
    with pytest.raises(umpc.errors.BadInputError):
        umpc.Spec.from_dict([1, 2])  # type: ignore[arg-type]


def test_controller_replays_the_simulation(ex31: umpc.Design) -> None:
    sim = umpc.simulate(ex31, runs=50, steps=20, seed=1)
    ctrl = ex31.controller()
    ctrl.reset(sim.x[:, 0])
    for k in range(20):
        np.testing.assert_allclose(ctrl.step(sim.x[:, k]), sim.u[:, k], atol=1e-9, rtol=0)
        assert ctrl.status == ["optimal"] * 50
    one = ex31.controller()
    one.reset(sim.x[3, 0])
    for k in range(20):
        np.testing.assert_allclose(one(sim.x[3, k]), sim.u[3, k], atol=1e-9, rtol=0)
    assert one.k == 20
    with pytest.raises(umpc.errors.BadInputError, match="batch"):
        one(sim.x[:2, 0])
    with pytest.raises(umpc.errors.BadInputError, match="2 entries"):
        one.step(np.zeros((1, 3)))


def test_memory_controller_replays_dcdc() -> None:
    d = umpc.design(DCDC)
    sim = umpc.simulate(d, runs=20, steps=25, seed=0)
    ctrl = d.controller()
    ctrl.reset(sim.x[:, 0])
    U = np.stack([ctrl.step(sim.x[:, k]) for k in range(25)], axis=1)
    np.testing.assert_allclose(U, sim.u, atol=1e-9, rtol=0)


def test_simulate_refuses_an_infeasible_x0(ex31: umpc.Design) -> None:
    with pytest.raises(umpc.errors.InfeasibleStateError):
        umpc.simulate(ex31, runs=2, steps=2, x0=np.array([99.0, 1.9]))
    with pytest.raises(umpc.errors.BadInputError, match="runs"):
        umpc.simulate(ex31, runs=0)


def test_verify_mwps_and_report(ex31: umpc.Design, tmp_path: Path) -> None:
    cert = umpc.verify_mwps(ex31, missions=500, confidence=0.95, threshold=0.99)
    assert cert["kind"] == "mwps-certificate" and cert["successes"] == 500
    assert cert["certified"] == (cert["lower_bound"] >= 0.99)
    refused = umpc.verify_mwps(ex31, missions=100, confidence=0.95, threshold=0.999)
    assert refused["certified"] is False  # a negative answer is a result, not an exception
    with pytest.raises(umpc.errors.BadInputError, match="confidence"):
        umpc.verify_mwps(ex31, missions=10, confidence=1.5, threshold=0.9)
    ex31.save(tmp_path)
    umpc.simulate(ex31, runs=20, steps=10).save(tmp_path)
    page = umpc.report(tmp_path)
    assert page == tmp_path / "report.html" and page.stat().st_size > 1000


def test_export_from_a_dict_spec_and_the_reference(tmp_path: Path) -> None:
    d = umpc.design(umpc.Spec.from_dict(ex31_dict()))
    paths = d.export(tmp_path, max_regions=1, certify_seconds=1)  # the QP alone
    assert [p.name for p in paths] == ["design.json", "controller.json"]
    doc = json.loads(paths[1].read_text(encoding="utf-8"))
    assert doc["explicit"] is None and "region budget of 1" in doc["explicit_omitted"]
    ref = umpc.load_controller(paths[1])
    sim = umpc.simulate(d, runs=3, steps=10, seed=2)
    for r in range(3):
        ref.reset(sim.x[r, 0])
        for k in range(10):
            u, region = ref.step(sim.x[r, k])
            assert region == 0 and np.abs(u - sim.u[r, k]).max() <= 1e-9
    with pytest.raises(umpc.errors.ArtifactError):
        umpc.load_controller(paths[0])  # design.json is not a controller


_CERT_FIELDS = ("decision", "procedure", "certified", "missions", "successes", "estimate",
                "lower_bound", "upper_bound", "guarantee", "confidence", "threshold",
                "sequential", "certifies", "stagewise", "mission_length", "seed")


def _cli_certificate(spec: Path, out: Path, *args: str) -> tuple[int, dict]:
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["verify-mwps", str(spec), "-o", str(out), "--json", *args])
    return code, json.loads(buf.getvalue())


@pytest.mark.parametrize(("max_missions", "decision"), [(None, "certified"),
                                                         (100, "undecided")])
def test_verify_mwps_auto_is_the_commands_certificate(ex31: umpc.Design, tmp_path: Path,
                                                      max_missions: int | None,
                                                      decision: str) -> None:
    """missions="auto": the anytime-valid sequential certificate of `--missions auto`, field
    for field (same spec, seed, threshold)."""
    extra = [] if max_missions is None else ["--max-missions", str(max_missions)]
    code, cli = _cli_certificate(EX31, tmp_path, "--missions", "auto", "--threshold", "0.99",
                                 *extra)
    api = umpc.verify_mwps(ex31, missions="auto", threshold=0.99, max_missions=max_missions)
    assert api["decision"] == cli["decision"] == decision
    assert code == (0 if decision == "certified" else 1)
    assert api["procedure"] == "beta-binomial-mixture-cs"
    for k in _CERT_FIELDS:
        assert api[k] == cli[k], k


@pytest.mark.slow
def test_verify_mwps_auto_refutes_like_the_command(tmp_path: Path) -> None:
    """A threshold above the true MWPS (ch6_binding, ≈ 0.91): refuted by both, after the
    same missions, with failures in them (a non-trivial confidence sequence)."""
    spec = ROOT / "configs" / "thesis" / "ch6_binding.yaml"
    d = umpc.design(umpc.load_spec(spec))
    code, cli = _cli_certificate(spec, tmp_path, "--missions", "auto", "--threshold", "0.95")
    api = umpc.verify_mwps(d, missions="auto", threshold=0.95)
    assert code == 1 and api["decision"] == cli["decision"] == "refuted"
    assert 0 < api["successes"] < api["missions"] and api["upper_bound"] < 0.95
    for k in _CERT_FIELDS:
        assert api[k] == cli[k], k


def test_verify_mwps_auto_options(ex31: umpc.Design) -> None:
    with pytest.raises(umpc.errors.BadInputError, match="auto"):
        umpc.verify_mwps(ex31, missions="many", threshold=0.9)
    with pytest.raises(umpc.errors.BadInputError, match="max_missions"):
        umpc.verify_mwps(ex31, missions=10, threshold=0.9, max_missions=100)
    with pytest.raises(umpc.errors.BadInputError, match="max_missions"):
        umpc.verify_mwps(ex31, missions="auto", threshold=0.9, max_missions=0)
    with pytest.raises(umpc.errors.BadInputError, match="threshold"):
        umpc.verify_mwps(ex31, missions="auto", threshold=1.0)
