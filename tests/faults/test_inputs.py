"""Bad input is exit 2 naming the field, before any work; Ctrl-C is exit 130 with one line;
a spec reads only files inside its folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import umpc_cli.pipeline.stages as pipeline
from umpc_cli.cli.app import main

from . import CH7, EX1


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main([str(a) for a in args])
    cap = capsys.readouterr()
    return code, cap.out, cap.err.replace("\n", " ")


def _samples_spec(folder: Path, file: str, method: str | None = None) -> Path:
    text = EX1.read_text().replace("distribution: {type: uniform}",
                                   f"distribution: {{type: samples, file: {file}}}")
    if method:
        text = text.replace("method: tube-tvcs", f"method: {method}")
        if not method.startswith("tube-"):  # a field only the tube methods use
            text = text.replace("  mrpi_epsilon: 1.0e-4", "")
    spec = folder / "spec.yaml"
    spec.write_text(text)
    return spec


@pytest.mark.parametrize("value", ["2", "-0.5", "nan"])
def test_bad_threshold_is_refused_before_any_work(value: str, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr("umpc_cli.pipeline.certify.obtain_design",
                        lambda *a, **k: pytest.fail("worked"))
    code, _, err = _run(capsys, "verify-mwps", CH7, "--threshold", value, "-o", tmp_path)
    assert code == 2 and "--threshold" in err, err


def test_nan_x0_is_refused_before_any_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr("umpc_cli.pipeline.comparison.obtain_design",
                        lambda *a, **k: pytest.fail("worked"))
    code, _, err = _run(capsys, "compare", EX1, "--methods", "tube-tvcs,tube-rigid",
                        "--x0", "nan,1", "-o", tmp_path)
    assert code == 2 and "--x0" in err, err


def test_ctrl_c_during_design_says_what_was_kept(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "make_design", interrupted)
    code, out, err = _run(capsys, "design", EX1, "-o", tmp_path / "o", "--json")
    assert code == 130 and "previous complete artifacts" in err
    assert json.loads(out)["exit_code"] == 130
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_sigint_in_a_real_process_is_130_with_one_line(tmp_path: Path) -> None:
    p = subprocess.Popen([sys.executable, "-m", "umpc_cli", "simulate", str(EX1), "--runs",
                          "1000000", "--steps", "6", "-o", str(tmp_path / "o")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "COLUMNS": "200"})
    chunks = tmp_path / "o" / ".chunks"
    deadline = time.monotonic() + 60
    while p.poll() is None and time.monotonic() < deadline:  # signal once a chunk is kept:
        if chunks.exists() and any(chunks.rglob("chunk-*.npz")):  # mid-run, whatever the load
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    lines = [ln for ln in err.splitlines() if "error" in ln]
    assert len(lines) == 1 and "Interrupted" in lines[0] and "resume" in lines[0], err
    assert "Traceback" not in err


def test_empty_samples_file_is_bad_input_not_an_interrupt(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    (tmp_path / "w.npy").write_bytes(b"")
    code, _, err = _run(capsys, "validate", _samples_spec(tmp_path, "w.npy"))
    assert code == 2 and "disturbance.distribution.file" in err and "not a readable" in err


@pytest.mark.parametrize(("make", "needle"), [
    (lambda d: np.save(d / "w.npy", np.ones((5, 2)) * 0.01 + 1j), "complex"),
    (lambda d: np.save(d / "w.npy", np.array([["a", "b"]])), "real numbers"),
    (lambda d: np.save(d / "w.npy", np.ones((5, 2))), "outside disturbance.set"),
    (lambda d: os.mkfifo(d / "w.npy"), "not a regular file"),
])
def test_bad_samples_are_refused_naming_the_field(make, needle: str, tmp_path: Path,  # noqa: ANN001
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    make(tmp_path)
    code, _, err = _run(capsys, "validate", _samples_spec(tmp_path, "w.npy"))
    assert code == 2 and "disturbance.distribution.file" in err and needle in err, err


def test_huge_npy_header_is_refused_before_allocation(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    with open(tmp_path / "w.npy", "wb") as fh:
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "<f8", "fortran_order": False, "shape": (10**11, 2)})
    code, _, err = _run(capsys, "validate", _samples_spec(tmp_path, "w.npy"))
    assert code == 2 and "(100000000000, 2)" in err and "budget" in err, err


def test_samples_outside_the_set_warn_for_a_stochastic_method(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    np.save(tmp_path / "w.npy", np.ones((5, 2)))
    code, _, err = _run(capsys, "validate", _samples_spec(tmp_path, "w.npy", "smpc-prs"))
    assert code == 0 and "warning: disturbance.distribution.file: 5 of 5 samples" in err, err


def test_spec_reads_only_inside_its_folder(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    outside = tmp_path / "secret.npy"
    np.save(outside, np.zeros((4, 2)))
    spec_dir = tmp_path / "pr"
    spec_dir.mkdir()
    (spec_dir / "link.npy").symlink_to(outside)
    for name, needle in [("../secret.npy", "no '..'"), (str(outside), "no absolute path"),
                         ("link.npy", "symlink leading outside")]:
        spec = _samples_spec(spec_dir, name)
        code, _, err = _run(capsys, "validate", spec)
        assert code == 2 and needle in err and "--allow-outside-files" in err, err
        assert _run(capsys, "validate", spec, "--allow-outside-files")[0] == 0


def test_help_json_is_one_json_document(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "simulate", "--help", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["exit_code"] == 0 and "--runs" in doc["help"]


@pytest.mark.parametrize(("args", "needle"), [
    (["simulate", EX1, "--steps", "100000000"], "1000 runs × 100000000 steps"),
    (["simulate", EX1, "--runs", "1000000000000"], "memory budget"),
    (["verify-mwps", CH7, "--length", "100000000"], "--length"),
])
def test_oversized_runs_are_refused_before_any_work(args: list, needle: str, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    for module in ("stages", "certify"):
        monkeypatch.setattr(f"umpc_cli.pipeline.{module}.obtain_design",
                            lambda *a, **k: pytest.fail("ran"))
    code, _, err = _run(capsys, *args, "-o", tmp_path)
    assert code == 3 and needle in err and "TimeLimitError" in err, err


@pytest.mark.parametrize(("text", "needle"), [
    ("horizon: 10\x00", "not allowed in YAML"),
    ("extra: " + "[" * 100000 + "]" * 100000, "nested too deeply"),
])
def test_hostile_yaml_is_bad_input(text: str, needle: str, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text(EX1.read_text() + text + "\n")
    code, _, err = _run(capsys, "validate", spec)
    assert code == 2 and needle in err, err


def test_fifo_as_spec_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    os.mkfifo(tmp_path / "s.yaml")
    code, _, err = _run(capsys, "validate", tmp_path / "s.yaml")
    assert code == 2 and "not a regular file" in err, err
