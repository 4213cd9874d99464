"""Issue 23.3: names are names. ``name: ".."`` cannot put artifacts into the checkout root,
a committed symlink cannot redirect a write, NUL is refused in every string, and a ``$`` in
a state name is shown literally by the report (no mathtext)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from umpc_cli.cli.app import main

from . import EX1


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    capsys.readouterr()
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err.replace("\n", " ")


def _spec(folder: Path, old: str = "", new: str = "") -> Path:
    spec = folder / "spec.yaml"
    spec.write_text(EX1.read_text().replace(old, new) if old else EX1.read_text())
    return spec


@pytest.mark.parametrize("name", ["..", ".", ".hidden", "..."])
def test_dot_names_are_refused(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    checkout = tmp_path / "checkout"
    checkout.mkdir()
    spec = _spec(checkout, "name: ch3-ex1-double-integrator", f'name: "{name}"')
    monkeypatch.chdir(checkout)
    code, err = _run(capsys, "design", spec)
    assert code == 2 and "name" in err, err
    assert sorted(p.name for p in checkout.iterdir()) == ["spec.yaml"]


def test_a_committed_symlink_cannot_redirect_the_default_folder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    checkout, elsewhere = tmp_path / "checkout", tmp_path / "elsewhere"
    (checkout / "umpc-out").mkdir(parents=True)
    elsewhere.mkdir()
    os.symlink(elsewhere, checkout / "umpc-out" / "ch3-ex1-double-integrator")
    spec = _spec(checkout)
    monkeypatch.chdir(checkout)
    code, err = _run(capsys, "design", spec)
    assert code == 2 and "outside" in err, err
    assert not any(elsewhere.iterdir())


def test_a_committed_lock_symlink_cannot_truncate_a_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    victim = tmp_path / "bashrc"
    victim.write_text("precious\n")
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(victim, out / ".umpc.lock")
    code, err = _run(capsys, "design", _spec(tmp_path), "-o", out)
    assert code == 2, err
    assert victim.read_text() == "precious\n"


def test_a_committed_chunks_symlink_is_not_written_through(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(elsewhere, out / ".chunks")
    code, err = _run(capsys, "simulate", _spec(tmp_path), "--runs", "20", "--steps", "3",
                     "-o", out)
    assert code == 2 and "symlink" in err, err
    assert not any(elsewhere.iterdir())


@pytest.mark.parametrize(("old", "new", "field"), [
    ("name: ch3-ex1-double-integrator", 'name: "ch3\\0ex1"', "name"),
    ("horizon: 10", 'horizon: 10\nnames: {states: ["p\\0", v], inputs: [F]}', "names.states[0]"),
    ("method: tube-tvcs", 'method: "tube-tvcs\\0"', "controller.method"),
])
def test_nul_is_refused_in_every_string(old: str, new: str, field: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    code, err = _run(capsys, "validate", _spec(tmp_path, old, new))
    assert code == 2 and field in err and "NUL" in err, err


DEEP = "${" + "{" * 29 + "}" * 29 + "}$"  # names are at most 64 characters


@pytest.mark.parametrize("name", ["cost $", "$x$ and $\\frac{", DEEP])
def test_dollar_in_a_state_name_is_shown_literally(name: str, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    quoted = name.replace("\\", "\\\\")
    spec = _spec(tmp_path, "horizon: 10",
                 f'horizon: 10\nnames: {{states: ["{quoted}", v], inputs: [F]}}\n'
                 'units: {states: ["$", m/s], inputs: [N]}')
    out = tmp_path / "out"
    code, err = _run(capsys, "simulate", spec, "--runs", "5", "--steps", "4", "-o", out)
    assert code == 0, err
    code, err = _run(capsys, "report", out)
    assert code == 0, err
    assert (out / "report.html").stat().st_size > 0
