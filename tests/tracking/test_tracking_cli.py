"""Tracking on the command line: bad references exit 2 naming the field, before any work;
simulation.json carries the targets, settling steps and offsets."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs" / "examples" / "dc_motor_tracking.yaml"
TEXT = MOTOR.read_text()


def _spec(tmp_path: Path, old: str, new: str) -> Path:
    assert old in TEXT
    p = tmp_path / "motor.yaml"
    p.write_text(TEXT.replace(old, new))
    return p


@pytest.mark.parametrize(("old", "new", "field"), [
    ("  r: [1.0]\n", "  r: [1.0, 0.0]\n", "reference.r"),
    ("  outputs: [angle]", "  outputs: [torque]", "reference.outputs[0]"),
    ("  outputs: [angle]", "  outputs: [5]", "reference.outputs[0]"),
    ("{step: 100, r: [-0.5]}", "{step: 100, r: [-0.5, 1]}", "simulation.reference[1].r"),
    ("{step: 100, r: [-0.5]}", "{step: 0, r: [-0.5]}", "simulation.reference[1].step"),
    ("{step: 100, r: [-0.5]}", "{step: 200, r: [-0.5]}", "simulation.reference[1].step"),
])
def test_bad_reference_is_exit_2_naming_the_field(tmp_path: Path, capsys, old: str,  # noqa: ANN001
                                                  new: str, field: str) -> None:
    spec = _spec(tmp_path, old, new)
    for cmd in ("validate", "simulate"):
        args = [cmd, str(spec)] + (["-o", str(tmp_path / "o")] if cmd != "validate" else [])
        assert main(args) == 2
        err = capsys.readouterr().err
        assert field in err and "line" in err and "Traceback" not in err, err
    assert not (tmp_path / "o" / "simulation.json").exists()


@pytest.mark.parametrize(("value", "says"), [
    ("1,2", "expected 1 finite numbers"), ("0:1;0:2", "increase strictly"),
    ("5:1", "start at step 0"), ("0:1;300:2", "out of range"), ("x", "not a comma"),
])
def test_bad_reference_option_is_exit_2(tmp_path: Path, capsys, value: str,  # noqa: ANN001
                                        says: str) -> None:
    assert main(["simulate", str(MOTOR), "-o", str(tmp_path), "--reference", value,
                 "--runs", "2"]) == 2
    err = capsys.readouterr().err
    assert "--reference" in err and says in err, err
    assert not (tmp_path / "simulation.json").exists()


def test_a_per_mission_method_refuses_a_schedule_option(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    spec = tmp_path / "reg.yaml"
    spec.write_text(TEXT.split("reference:\n  r:")[0] + "simulation: {x0: [0, 0], steps: 10}\n")
    assert main(["simulate", str(spec), "-o", str(tmp_path), "--method", "smpc-mwps",
                 "--reference", "0:1,0;5:-0.5,0"]) == 2
    err = capsys.readouterr().err
    assert "--reference" in err and "smpc-mwps" in err and "per mission" in err, err


def test_simulation_json_reports_targets_and_settling(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    assert main(["simulate", str(MOTOR), "-o", str(tmp_path), "--runs", "4",
                 "--reference", "0:1;100:2.5", "--json"]) == 0
    doc = json.loads((tmp_path / "simulation.json").read_text())
    t = doc["tracking"]
    assert t["outputs"] == ["angle"] and t["infeasible_steps"] == 0
    first, second = t["segments"]
    assert (first["start"], first["end"], second["start"], second["end"]) == (0, 100, 100, 200)
    assert first["target"]["admissible"] and not second["target"]["admissible"]
    assert second["target"]["y_s"][0] < 2.0  # the angle limit, tightened
    assert first["settling_step"]["unsettled_runs"] == 0
    assert 0 < first["settling_step"]["max"] < 100
    assert len(first["settling_step"]["per_run"]) == 4
    assert first["offset"]["to_r"][0] < 0.02
    assert second["offset"]["to_target"][0] < 0.02 and second["offset"]["to_r"][0] > 0.5
    assert len(t["error_per_step"]["max"]) == 200


def test_outputs_track_with_their_limits_and_the_report_draws_r(tmp_path: Path) -> None:
    """y = Cx with constraints.output: the target is tightened by the output limit; the
    report draws the tracked output with r and the target."""
    spec = tmp_path / "motor_out.yaml"
    spec.write_text(TEXT.replace("  outputs: [angle]", "  outputs: [shaft]")
                    .replace("reference:\n  r:", "outputs: {C: [[1, 0]], names: [shaft], "
                             "units: [rad]}\nreference:\n  r:")
                    .replace("  input: {box: {lower: [-1], upper: [1]}}\n",
                             "  input: {box: {lower: [-1], upper: [1]}}\n"
                             "  output: {box: {lower: [-1.5], upper: [1.5]}}\n"))
    out = tmp_path / "o"
    assert main(["simulate", str(spec), "-o", str(out), "--runs", "3", "--reference",
                 "0:1;100:2", "-q"]) == 0
    t = json.loads((out / "simulation.json").read_text())["tracking"]
    assert t["outputs"] == ["shaft"] and t["infeasible_steps"] == 0
    high = t["segments"][1]["target"]
    assert not high["admissible"] and 1.4 < high["y_s"][0] < 1.5  # 1.5·λ·(1 − h(S, η))
    assert t["segments"][1]["offset"]["to_target"][0] < 0.01
    assert main(["report", str(out), "-q"]) == 0
    html = (out / "report.html").read_text()
    assert "Tracked outputs with the setpoint r" in html


def test_compare_tracks_per_method(tmp_path: Path) -> None:
    """compare with a reference: the tracking methods run (the domain on x: θ_r is in the
    cost only), the rigid and the time-varying tubes alike."""
    assert main(["compare", str(MOTOR), "--methods", "tube-rigid,tube-tvcs", "--runs", "2",
                 "--steps", "60", "--reference", "0:1;30:-0.5", "-o", str(tmp_path), "-q"]) == 0
    doc = json.loads((tmp_path / "comparison.json").read_text())
    for name in ("tube-rigid", "tube-tvcs"):
        entry = doc["methods"][name]
        assert entry["status"] == "ok" and entry["infeasible_steps"] == 0, entry["reason"]
        values = entry["domain"]["support"]["values"]
        assert values[0] == pytest.approx(2.0, abs=1e-3)  # |angle| ≤ 2
        assert values[2] == pytest.approx(2.0, abs=1e-3)


def test_the_certificate_names_the_setpoints_it_is_about(tmp_path: Path) -> None:
    assert main(["verify-mwps", str(MOTOR), "--missions", "10", "--threshold", "0.5",
                 "--reference", "0:1;50:-0.5", "-o", str(tmp_path), "-q"]) == 0
    what = json.loads((tmp_path / "certificate.json").read_text())["certifies"]
    assert what["reference"]["schedule"] == [{"step": 0, "r": [1.0]}, {"step": 50, "r": [-0.5]}]


EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def _ex31(tmp_path: Path, method: str = "tube-rigid") -> Path:
    text = (EX31.read_text().replace("method: tube-tvcs", f"method: {method}")
            .replace("x0: [48.5, -8.4]", "x0: [0, 0]"))
    p = tmp_path / "ex31.yaml"
    p.write_text(text + "reference: {r: [5], outputs: [0]}\n")
    return p


def test_costs_are_measured_from_the_target(tmp_path: Path) -> None:
    """mean_cost and compare's common cost under a reference: from (x_s, u_s), so a loop
    that starts at its target and holds it costs ~0 (from the origin it would cost
    T·x_sᵀQx_s = 40·10·1 = 400)."""
    spec = tmp_path / "motor.yaml"
    spec.write_text(TEXT.replace("  x0: [0, 0]", "  x0: [1, 0]")
                    .replace("    - {step: 100, r: [-0.5]}\n", ""))
    out = tmp_path / "s"
    assert main(["simulate", str(spec), "-o", str(out), "--runs", "2", "--steps", "40",
                 "-q"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    assert 0 <= doc["mean_cost"] < 1.0, doc["mean_cost"]
    out = tmp_path / "c"
    assert main(["compare", str(spec), "--methods", "tube-rigid,nominal", "--runs", "2",
                 "--steps", "40", "-o", str(out), "-q"]) == 0
    for m in json.loads((out / "comparison.json").read_text())["methods"].values():
        assert 0 <= m["closed_loop_cost"]["mean"] < 1.0, m["closed_loop_cost"]


def test_settling_into_the_guaranteed_band(tmp_path: Path) -> None:
    """Ex. 3.1, r = 5: S's band on x1 (0.25) is wider than 2 % of the step (0.1), so some
    runs never settle at 2 %; every run settles into max(2 %, the band)."""
    out = tmp_path / "o"
    assert main(["simulate", str(_ex31(tmp_path)), "-o", str(out), "--runs", "30",
                 "--steps", "60", "-q"]) == 0
    t = json.loads((out / "simulation.json").read_text())["tracking"]
    band = t["guaranteed_band"]
    assert band["set"] == "S" and 0.2 < band["half_width"][0] < 0.3, band
    seg = t["segments"][0]
    assert seg["settling_step"]["unsettled_runs"] > 0
    assert seg["settling_step_band"]["unsettled_runs"] == 0
    assert seg["settling_step_band"]["max"] < 20
