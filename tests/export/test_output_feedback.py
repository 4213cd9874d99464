"""``umpc export --format c`` of an output-feedback design: the C step keeps the estimate
x̂, reads y, runs the law on x̂_k and then the observer update with y_k, in the order of
the simulated controller; it replays ``umpc simulate``'s inputs and estimates
(trajectories.npz) to 1e-12, with the explicit and the implicit law."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from umpc_cli.cli.app import main
from umpc_cli.core.controllers.export import ReferenceController, from_document

from .conftest import OF_DRIVER, compile_driver, replay_measured

ROOT = Path(__file__).resolve().parents[2]
EX31_OF = ROOT / "configs" / "examples" / "ex31_output_feedback.yaml"
RUNS, STEPS = 60, 30
LAWS = {"explicit": ("tube-tvcs", 6, ["--law", "explicit"]),
        "implicit": ("tube-mayne-langson", 10, ["--law", "implicit", "--certify-seconds", "1"])}
"""Method, horizon and law exported: tube-mayne-langson also keeps its nominal state z;
the explicit law's horizon is 6 (a shorter enumeration)."""


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    """Per law: (export folder, controller.json, compiled replay, trajectories.npz) of
    Ex. 3.1 with y = x₁ + v, all through the CLI."""
    made: dict[str, tuple[Path, dict, Path, dict]] = {}

    def get(law: str) -> tuple[Path, dict, Path, dict]:
        if law not in made:
            tmp = tmp_path_factory.mktemp(law)
            spec = yaml.safe_load(EX31_OF.read_text(encoding="utf-8"))
            method, spec["horizon"], args = LAWS[law]
            spec["controller"]["method"] = method
            path = tmp / "spec.yaml"
            path.write_text(yaml.safe_dump(spec), encoding="utf-8")
            design, sim, out = tmp / "design", tmp / "sim", tmp / "c"
            assert main(["design", str(path), "-o", str(design), "--quiet"]) == 0
            assert main(["export", str(design), "--format", "c", "-o", str(out), *args,
                         "--quiet"]) == 0
            assert main(["simulate", str(path), "-o", str(sim), "--runs", str(RUNS),
                         "--steps", str(STEPS), "--seed", "4", "--quiet"]) == 0
            with np.load(sim / "trajectories.npz") as z:
                traj = {k: z[k] for k in ("x", "u", "v", "xhat")}
            doc = json.loads((out / "controller.json").read_text(encoding="utf-8"))
            made[law] = out, doc, compile_driver(out, driver=OF_DRIVER), traj
        return made[law]

    return get


def measurements(doc: dict, traj: dict) -> np.ndarray:
    """``y_k = C x_k + v_k`` of the simulated runs."""
    C = np.asarray(doc["estimator"]["C"], dtype=float)
    return traj["x"][:, :-1] @ C.T + traj["v"]


@pytest.mark.parametrize("law", sorted(LAWS))
def test_c_replays_simulate_with_the_estimator(exported, law: str) -> None:  # noqa: ANN001
    _, doc, exe, traj = exported(law)
    assert doc["evaluator"] == law
    u, status, its, xhat = replay_measured(exe, traj["x"][:, 0], measurements(doc, traj),
                                           traj["u"].shape[2])
    assert np.all(status >= 0)  # a region of the explicit law, UMPC_OK of the implicit one
    assert np.abs(xhat - traj["xhat"][:, :-1]).max() <= 1e-12
    assert np.abs(u - traj["u"]).max() <= 1e-12
    if law == "implicit":
        assert its.max() <= doc["implicit"]["certificate"]["iteration_limit"]


@pytest.mark.parametrize("law", sorted(LAWS))
def test_controller_json_holds_the_estimator(exported, law: str) -> None:  # noqa: ANN001
    """The observer of design.json, its order and x̂₀; the Python evaluator of
    controller.json replays the run too."""
    folder, doc, _, traj = exported(law)
    design = json.loads((folder.parent / "design" / "design.json").read_text(encoding="utf-8"))
    est, of = doc["estimator"], design["output_feedback"]
    np.testing.assert_array_equal(np.asarray(est["L"]), np.asarray(of["L"]))
    np.testing.assert_array_equal(np.asarray(est["C"]), np.asarray(of["C"]))
    assert est["n_y"] == 1 and "x̂_0 = x_0" in est["initial"]
    h = (folder / "umpc_controller.h").read_text(encoding="utf-8")
    assert "#define UMPC_NY 1 " in h and "#define UMPC_NX 2" in h
    assert "void umpc_set_estimate(umpc_state *s, const double *x0);" in h
    qp, ex = from_document(doc)
    ref = ReferenceController(qp, ex)
    Y = measurements(doc, traj)
    for run in range(5):
        ref.reset(traj["x"][run, 0])
        for k in range(STEPS):
            np.testing.assert_allclose(ref.xhat, traj["xhat"][run, k], rtol=0, atol=1e-12)
            u, _ = ref.step(Y[run, k])
            np.testing.assert_allclose(u, traj["u"][run, k], rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", ["ppi", "prs"])
def test_c_replays_stochastic_output_feedback(method: str, tmp_path: Path) -> None:
    """smpc-ppi / smpc-prs with y = x₁ + v (their shipped examples): the implicit C step
    with the estimator replays simulate's u and x̂ within DAQP's tolerance (simulate solves
    the QP with proxsuite: measured 9.6e-10 for ppi, 9.4e-16 for prs)."""
    spec = ROOT / "configs" / "examples" / f"ex31_{method}_output_feedback.yaml"
    design, sim, out = tmp_path / "design", tmp_path / "sim", tmp_path / "c"
    assert main(["design", str(spec), "-o", str(design), "--quiet"]) == 0
    assert main(["export", str(design), "--format", "c", "-o", str(out), "--law", "implicit",
                 "--certify-seconds", "1", "--quiet"]) == 0
    assert main(["simulate", str(spec), "-o", str(sim), "--runs", "20", "--steps", "25",
                 "--seed", "4", "--quiet"]) == 0
    with np.load(sim / "trajectories.npz") as z:
        traj = {k: z[k] for k in ("x", "u", "v", "xhat")}
    doc = json.loads((out / "controller.json").read_text(encoding="utf-8"))
    assert doc["evaluator"] == "implicit" and doc["estimator"]["n_y"] == 1
    exe = compile_driver(out, driver=OF_DRIVER)
    u, status, _, xhat = replay_measured(exe, traj["x"][:, 0], measurements(doc, traj),
                                         traj["u"].shape[2])
    tol = doc["implicit"]["primal_tolerance"] * (1.0 + float(np.abs(traj["u"]).max()))
    assert np.all(status == 0)
    assert np.abs(u - traj["u"]).max() <= tol
    assert np.abs(xhat - traj["xhat"][:, :-1]).max() <= tol
