"""The CLI through its real entry point: ``umpc_cli.cli.app.main(argv) -> int`` in process,
and the installed ``umpc`` script in a subprocess."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from . import run

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
HEADER = ("umpc_version", "kind", "spec_name", "spec_sha256", "method", "created")
DESIGN_FIELDS = (*HEADER, "K", "P", "sets", "tightening", "checks", "qp_size", "timings_s")


def spec_with(tmp_path: Path, old: str, new: str) -> Path:
    text = EX31.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "spec.yaml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


# --- validate / schema -----------------------------------------------------------------------


def test_validate_prints_a_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "validate", EX31)
    assert code == 0
    assert out == ""  # diagnostics go to stderr; stdout is for --json
    assert "ch3-ex1-double-integrator: valid spec" in err
    assert "n = 2 states, m = 1 inputs" in err and "stage constraint rows" in err
    assert "Traceback" not in err


def test_validate_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "validate", EX31, "--json")
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert doc["valid"] is True and doc["spec_name"] == "ch3-ex1-double-integrator"
    assert len(doc["spec_sha256"]) == 64


def test_schema_is_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "schema")
    assert code == 0
    schema = json.loads(out)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert {"system", "constraints", "cost", "horizon"} <= set(schema["properties"])


# --- design ----------------------------------------------------------------------------------


def test_design_writes_the_contract_fields(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "design", EX31, "-o", tmp_path)
    assert code == 0 and out == ""
    assert "wrote" in err and "X_O ⊆ int X_0 (3.16)" in err
    doc = json.loads((tmp_path / "design.json").read_text(encoding="utf-8"))
    for key in DESIGN_FIELDS:
        assert key in doc, key
    assert doc["kind"] == "design" and doc["method"] == "tube-tvcs"
    assert doc["spec_name"] == "ch3-ex1-double-integrator"
    np.testing.assert_allclose(doc["K"], [[-0.6609, -1.3261]], atol=5e-5)
    X_f = doc["sets"]["X_f"]
    assert np.asarray(X_f["A"]).shape == (5, 2) and len(X_f["b"]) == 5
    assert np.asarray(doc["tightening"]["f"]).shape == (10, 7)
    assert len(doc["tightening"]["g"]) == 5
    assert all({"name", "ok", "detail"} <= set(c) and c["ok"] for c in doc["checks"])
    assert doc["qp_size"] == {"variables": 32, "equalities": 20, "inequalities": 80}
    assert all(isinstance(v, float) and v >= 0 for v in doc["timings_s"].values())
    assert not list(tmp_path.glob("*.tmp*"))  # atomic write left no temporary file


def test_design_json_prints_only_json(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "design", EX31, "-o", tmp_path, "--json")
    assert code == 0 and err == ""
    doc = json.loads(out)  # the whole of stdout is one JSON document
    assert doc["kind"] == "design"
    on_disk = json.loads((tmp_path / "design.json").read_text(encoding="utf-8"))
    assert doc["K"] == on_disk["K"] and doc["sets"] == on_disk["sets"]


def test_failed_design_json_is_one_document(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """A ✗ (Mayne–Langson's smaller domain excludes Ex. 3.1's x₀) is exit 1, design.json
    is still written, and stdout under --json holds the error as its only document."""
    code, out, _ = run(capsys, "design", EX31, "-o", tmp_path, "--method",
                       "tube-mayne-langson", "--json")
    assert code == 1
    doc = json.loads(out)  # raises on a second document
    assert doc["exit_code"] == 1 and doc["error"]["type"] == "AssumptionError"
    assert (tmp_path / "design.json").is_file()


def test_design_quiet_prints_nothing(tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "design", EX31, "-o", tmp_path, "--quiet")
    assert code == 0 and out == "" and err == ""
    assert (tmp_path / "design.json").is_file()


def test_design_method_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, _ = run(capsys, "design", EX31, "-o", tmp_path, "--method", "tube-rigid", "-q")
    assert code == 0
    doc = json.loads((tmp_path / "design.json").read_text(encoding="utf-8"))
    assert doc["method"] == "tube-rigid"
    assert {"S", "Z_f"} <= set(doc["sets"])
    assert "h_S" in doc["tightening"]


def test_design_default_output_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, _ = run(capsys, "design", EX31, "-q")
    assert code == 0
    assert (tmp_path / "umpc-out" / "ch3-ex1-double-integrator" / "design.json").is_file()


def test_unknown_method_is_bad_input(tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "design", EX31, "-o", tmp_path, "--method", "tube-tvc")
    assert code == 2
    assert "--method" in err and "did you mean 'tube-tvcs'" in err
    assert "Traceback" not in err and not (tmp_path / "design.json").exists()


def test_missing_file_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "design", tmp_path / "nope.yaml", "-o", tmp_path / "out")
    assert code == 2 and "nope.yaml" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_bad_option_value_is_bad_input(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "simulate", EX31, "-o", tmp_path, "--runs", "0")
    assert code == 2 and "--runs" in err and "Traceback" not in err


# --- simulate --------------------------------------------------------------------------------


def simulate(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, *extra: str
             ) -> tuple[dict, dict[str, np.ndarray]]:
    out_dir = tmp_path / name
    code, out, err = run(capsys, "simulate", EX31, "-o", out_dir, "--runs", "20",
                         "--steps", "5", "-q", *extra)
    assert code == 0, err
    doc = json.loads((out_dir / "simulation.json").read_text(encoding="utf-8"))
    with np.load(out_dir / "trajectories.npz") as z:
        arrays = {k: z[k] for k in z.files}
    return doc, arrays


def test_simulate_artifacts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc, arr = simulate(tmp_path, capsys, "a")
    for key in (*HEADER, "runs", "steps", "seed", "x0", "state_violation_rate",
                "input_violation_rate", "mission_success_rate", "mean_cost", "entry_step",
                "solver", "timings_s"):
        assert key in doc, key
    assert doc["kind"] == "simulation" and doc["runs"] == 20 and doc["steps"] == 5
    assert len(doc["state_violation_rate"]) == 5 and len(doc["input_violation_rate"]) == 5
    assert {"status_counts", "fallbacks", "solve_time_s"} <= set(doc["solver"])
    assert {"median", "p95", "max"} <= set(doc["solver"]["solve_time_s"])
    assert set(doc["entry_step"]) == {"X_f", "X_O"}
    assert arr["x"].shape == (20, 6, 2) and arr["u"].shape == (20, 5, 1)
    assert arr["w"].shape == (20, 5, 2) and arr["z"].shape == (20, 5, 2)
    assert arr["status"].shape == (20, 5)
    np.testing.assert_array_equal(arr["x"][:, 0], np.tile([48.5, -8.4], (20, 1)))
    # the recorded trajectory obeys x⁺ = Ax + Bu + w
    A, B = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]])
    pred = arr["x"][:, :-1] @ A.T + arr["u"] @ B.T + arr["w"]
    np.testing.assert_allclose(arr["x"][:, 1:], pred, atol=1e-12)
    assert np.all(np.abs(arr["w"]) <= 0.1 + 1e-15)  # drawn from W
    assert np.all(np.abs(arr["u"]) <= 1 + 1e-7)  # robust constraint satisfaction
    assert doc["mission_success_rate"] == 1.0


def test_simulation_json_says_which_law_was_simulated(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A --disturbance vertices run is not mistaken for one of the spec's law."""
    code, _, _ = run(capsys, "simulate", EX31, "-o", tmp_path / "v", "--runs", "20",
                     "--steps", "5", "--disturbance", "vertices", "-q")
    assert code == 0
    law = json.loads((tmp_path / "v" / "simulation.json").read_text())["disturbance_law"]
    assert law == {"distribution": "uniform over 4 vertices of the set",
                   "source": "--disturbance"}
    code, _, _ = run(capsys, "simulate", EX31, "-o", tmp_path / "s", "--runs", "20",
                     "--steps", "5", "-q")
    assert code == 0
    law = json.loads((tmp_path / "s" / "simulation.json").read_text())["disturbance_law"]
    assert law == {"distribution": "uniform on the set", "source": "spec"}


def test_simulate_same_seed_same_numbers(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    d1, a1 = simulate(tmp_path, capsys, "s1", "--seed", "7")
    d2, a2 = simulate(tmp_path, capsys, "s2", "--seed", "7")
    for k in ("x", "u", "w", "z", "status"):
        np.testing.assert_array_equal(a1[k], a2[k])
    assert d1["mean_cost"] == d2["mean_cost"]
    assert d1["state_violation_rate"] == d2["state_violation_rate"]
    _, a3 = simulate(tmp_path, capsys, "s3", "--seed", "8")
    assert not np.array_equal(a1["w"], a3["w"])


def test_simulate_infeasible_x0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = spec_with(tmp_path, "x0: [48.5, -8.4]", "x0: [90, -20]")
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "simulate", spec, "-o", out_dir, "--runs", "5", "--steps", "2")
    assert code == 1
    assert "x0" in err and "outside the feasible set" in err
    assert "InfeasibleStateError" in err and "Traceback" not in err
    assert not (out_dir / "simulation.json").exists()
    assert not (out_dir / "trajectories.npz").exists()


def test_debug_shows_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = spec_with(tmp_path, "x0: [48.5, -8.4]", "x0: [90, -20]")
    code, _, err = run(capsys, "simulate", spec, "-o", tmp_path / "o", "--runs", "2",
                       "--steps", "2", "--debug")
    assert code == 1 and "Traceback" in err


def test_error_with_json_is_one_json_object(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    spec = spec_with(tmp_path, "x0: [48.5, -8.4]", "x0: [90, -20]")
    code, out, _ = run(capsys, "simulate", spec, "-o", tmp_path / "o", "--json")
    assert code == 1
    doc = json.loads(out)
    assert doc["exit_code"] == 1 and doc["error"]["type"] == "InfeasibleStateError"


# --- the installed script --------------------------------------------------------------------


def umpc_command() -> list[str]:
    exe = shutil.which("umpc")
    return [exe] if exe else [sys.executable, "-m", "umpc_cli"]


def test_installed_script_design_json(tmp_path: Path) -> None:
    proc = subprocess.run([*umpc_command(), "design", str(EX31), "-o", str(tmp_path), "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["kind"] == "design"  # no HiGHS banner, nothing else
    assert proc.stderr == ""


def test_installed_script_exit_code_of_a_bad_spec(tmp_path: Path) -> None:
    bad = ROOT / "tests" / "data" / "bad_specs" / "unknown_key.yaml"
    proc = subprocess.run([*umpc_command(), "validate", str(bad)], capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert "unknown key 'horizn'" in proc.stderr and "Traceback" not in proc.stderr


def test_no_arguments_prints_help_and_is_a_usage_error(capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    code, out, err = run(capsys)
    assert code == 2
    assert "Usage" in out + err
    assert "InternalError" not in err and "Traceback" not in err
