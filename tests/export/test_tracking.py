"""``umpc export --format c`` of a tracking design (``reference``): the setpoint r is an
input of the C step, which computes its target θ_r with the target QP (DAQP) when r
changes, then solves the tracking QP at p = (x, θ_r) (or (x, z, θ_r)); replayed against
``umpc simulate`` with a setpoint change mid-run, all through the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import umpc
from umpc_cli.cli.app import main
from umpc_cli.core.controllers.export import export_qp
from umpc_cli.core.solvers.ldp import dense_ldp
from umpc_cli.core.verification.iterations import dual_active_set

from .conftest import TRACKING_DRIVER, compile_driver, replay_tracking

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs" / "examples" / "dc_motor_tracking.yaml"
RUNS, STEPS, CHANGE = 40, 40, 20
SCHEDULE = {0: 1.0, CHANGE: -0.5}


def setpoints(runs: int, steps: int) -> np.ndarray:
    """The setpoint in force at each step of SCHEDULE, (runs, steps, 1)."""
    k = np.arange(steps)[None, :, None]
    return np.where(k < CHANGE, SCHEDULE[0], SCHEDULE[CHANGE]) * np.ones((runs, 1, 1))


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    """Per method: (export folder, controller.json, compiled replay, trajectories.npz,
    the export's console output) of the DC motor tracking its angle."""
    made: dict[str, tuple] = {}

    def get(method: str, capsys) -> tuple:  # noqa: ANN001
        if method not in made:
            tmp = tmp_path_factory.mktemp(method)
            design, sim, out = tmp / "design", tmp / "sim", tmp / "c"
            assert main(["design", str(MOTOR), "--method", method, "-o", str(design),
                         "--quiet"]) == 0
            capsys.readouterr()
            assert main(["export", str(design), "--format", "c", "-o", str(out),
                         "--certify-seconds", "1"]) == 0
            console = capsys.readouterr()
            schedule = ";".join(f"{k}:{r}" for k, r in SCHEDULE.items())
            assert main(["simulate", str(MOTOR), "--method", method, "-o", str(sim),
                         "--runs", str(RUNS), "--steps", str(STEPS), "--reference", schedule,
                         "--seed", "2", "--quiet"]) == 0
            with np.load(sim / "trajectories.npz") as z:
                traj = {k: z[k] for k in ("x", "u")}
            doc = json.loads((out / "controller.json").read_text(encoding="utf-8"))
            made[method] = (out, doc, compile_driver(out, driver=TRACKING_DRIVER), traj,
                            console.out + console.err)
        return made[method]

    return get


def targets(method: str) -> dict[float, np.ndarray]:
    """umpc's target θ_r of each setpoint of SCHEDULE."""
    tr = umpc.design(MOTOR, method=method).core.data["tracking"]
    return {r: tr.target(np.array([r])).theta for r in SCHEDULE.values()}


def test_c_replays_a_setpoint_change(exported, capsys) -> None:  # noqa: ANN001
    """tube-mayne-langson (p = (x, z, θ_r)): the C's inputs are simulate's to 1e-12 across
    the change of r at step 20, and its targets are umpc's."""
    _, doc, exe, traj, console = exported("tube-mayne-langson", capsys)
    assert doc["evaluator"] == "implicit" and doc["parameter_blocks"] == ["x", "z", "θ_r"]
    assert "explicit law not exported: with a reference" in console
    x = traj["x"][:, :-1]
    u, status, its, theta = replay_tracking(exe, x, setpoints(RUNS, STEPS), 1,
                                            doc["tracking"]["n_theta"])
    assert np.all(status == 0)
    assert its.max() <= doc["implicit"]["certificate"]["iteration_limit"]
    th = targets("tube-mayne-langson")
    assert np.abs(theta[:, :CHANGE] - th[1.0]).max() <= 1e-12
    assert np.abs(theta[:, CHANGE:] - th[-0.5]).max() <= 1e-12
    assert np.abs(u - traj["u"]).max() <= 1e-12
    assert np.abs(traj["u"][:, CHANGE] - traj["u"][:, CHANGE - 1]).max() > 0.1  # r matters


def test_c_is_daqps_answer_at_x_and_the_target(exported, capsys) -> None:  # noqa: ANN001
    """tube-rigid (p = (x, θ_r)), whose input saturates after each change: the C equals
    the reference dual active-set method at (x, θ_r(r)) to 1e-12, and simulate within
    DAQP's primal tolerance (its answer may leave a row exceeded by up to 1e-6 σ: 7.8e-8
    here, 4e-5 in u)."""
    _, doc, exe, traj, _ = exported("tube-rigid", capsys)
    assert doc["parameter_blocks"] == ["x", "θ_r"]
    x = traj["x"][:, :-1]
    R = setpoints(RUNS, STEPS)
    u, status, _, _ = replay_tracking(exe, x, R, 1, 1)
    assert np.all(status == 0)
    qp = export_qp(umpc.design(MOTOR, method="tube-rigid").core)
    ldp = dense_ldp(qp)
    th = targets("tube-rigid")
    worst = 0.0
    for i in range(0, RUNS, 4):
        for k in range(STEPS):
            p = np.r_[x[i, k], th[float(R[i, k, 0])]]
            _, _, W = dual_active_set(ldp, ldp.rhs(p))
            MW = ldp.M[list(W)]
            lam = -np.linalg.solve(MW @ MW.T, ldp.rhs(p)[list(W)])
            d = ldp.Rinv @ (-MW.T @ lam - ldp.shift(p))
            worst = max(worst, float(np.abs(qp.U @ d + qp.V @ p - u[i, k]).max()))
    assert worst <= 1e-12
    assert np.abs(u - traj["u"]).max() <= 1e-4


def test_the_header_and_controller_json_name_the_setpoint(exported, capsys) -> None:  # noqa: ANN001
    folder, doc, _, _, _ = exported("tube-mayne-langson", capsys)
    h = (folder / "umpc_controller.h").read_text(encoding="utf-8")
    for line in ("#define UMPC_NR 1 ", "#define UMPC_NT 1 ", "#define UMPC_TARGET_MAX_ITERATIONS"):
        assert line in h
    tr, tgt = doc["tracking"], doc["implicit"]["target"]
    assert tr["n_r"] == 1 and tr["N"] and tr["Theta"]["A"]
    lo, hi = tgt["setpoint_box"]["lower"][0], tgt["setpoint_box"]["upper"][0]
    assert lo < -0.5 and hi > 1.0  # the schedule's setpoints are covered
    assert tgt["certificate"]["method"] in ("exact", "bound", "empirical")
    assert "θ_r in Θ_λ" in doc["implicit"]["parameter_set"]


def test_law_explicit_with_a_reference_writes_nothing(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    design = tmp_path / "d"
    assert main(["design", str(MOTOR), "-o", str(design), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["export", str(design), "--format", "c", "--law", "explicit", "-o",
                 str(tmp_path / "c")]) == 1
    err = capsys.readouterr().err
    assert "with a reference" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())


def test_measurement_and_reference_together(tmp_path: Path) -> None:
    """Output feedback and a setpoint in one step (tube-mayne-langson, y = angle + v): the
    C keeps x̂, takes y and r, and replays simulate's inputs and estimates to 1e-12."""
    from .conftest import OF_DRIVER, replay_measured

    spec = yaml.safe_load(MOTOR.read_text(encoding="utf-8"))
    spec["measurement"] = {"C": [[1, 0]], "noise": {
        "set": {"box": {"lower": [-0.001], "upper": [0.001]}},
        "distribution": {"type": "uniform"}}}
    spec["controller"]["method"] = "tube-mayne-langson"
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    design, sim, out = tmp_path / "d", tmp_path / "s", tmp_path / "c"
    schedule = ";".join(f"{k}:{r}" for k, r in SCHEDULE.items())
    assert main(["design", str(path), "-o", str(design), "--quiet"]) == 0
    assert main(["export", str(design), "--format", "c", "-o", str(out),
                 "--certify-seconds", "1", "--quiet"]) == 0
    assert main(["simulate", str(path), "-o", str(sim), "--runs", "20", "--steps",
                 str(STEPS), "--reference", schedule, "--seed", "3", "--quiet"]) == 0
    doc = json.loads((out / "controller.json").read_text(encoding="utf-8"))
    assert doc["estimator"]["n_y"] == 1 and doc["tracking"]["n_r"] == 1
    with np.load(sim / "trajectories.npz") as z:
        x, u_sim, v, xhat = z["x"], z["u"], z["v"], z["xhat"]
    Y = x[:, :-1] @ np.asarray(doc["estimator"]["C"]).T + v
    u, status, _, xh = replay_measured(compile_driver(out, driver=OF_DRIVER), x[:, 0], Y, 1,
                                       setpoints(20, STEPS))
    assert np.all(status == 0)
    assert np.abs(xh - xhat[:, :-1]).max() <= 1e-12
    assert np.abs(u - u_sim).max() <= 1e-12
