"""Issue 23.4: documents are checked for what they say. A forged but self-consistent set
(the manifest's hash updated too) whose certificate claims more than its counts, whose
arrays have the wrong shape, or whose design sets are malformed is exit 2 naming the
field — never rendered, never exit 3."""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.cli.app import main

from . import CH7, EX1


@pytest.fixture(scope="module")
def certified(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cert") / "c"
    assert main(["verify-mwps", str(CH7), "--missions", "2000", "-o", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "s"
    assert main(["design", str(EX1), "-o", str(out), "--quiet"]) == 0
    assert main(["simulate", str(EX1), "--runs", "20", "--steps", "5", "-o", str(out),
                 "--quiet"]) == 0
    return out


def _reseal(folder: Path, name: str) -> None:
    """Update the manifest's hash of ``name``: a careful forger."""
    m = json.loads((folder / "manifest.json").read_text())
    for s in m["sets"].values():
        if name in s["files"]:
            s["files"][name] = hashlib.sha256((folder / name).read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(m))


def _forge_json(src: Path, tmp: Path, name: str, edit: Callable[[dict], None]) -> Path:
    d = tmp / "forged"
    shutil.copytree(src, d)
    doc = json.loads((d / name).read_text())
    edit(doc)
    (d / name).write_text(json.dumps(doc))
    _reseal(d, name)
    return d


def _report(capsys: pytest.CaptureFixture[str], folder: Path) -> tuple[int, str]:
    capsys.readouterr()
    code = main(["report", str(folder)])
    return code, capsys.readouterr().err.replace("\n", " ")


def _zero_successes(c: dict) -> None:
    c["successes"] = 0


def _estimate_zero(c: dict) -> None:
    c["successes"], c["estimate"] = 0, 0.0


def _claims_more(c: dict) -> None:
    c["successes"], c["estimate"] = 1500, 0.75  # bounds left as they were


@pytest.mark.parametrize(("edit", "field"), [
    (_zero_successes, "estimate"),
    (_estimate_zero, "lower_bound"),
    (_claims_more, "lower_bound"),
])
def test_a_certificate_must_agree_with_its_counts(edit: Callable[[dict], None], field: str,
                                                  certified: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    d = _forge_json(certified, tmp_path, "certificate.json", edit)
    code, err = _report(capsys, d)
    assert code == 2 and f"'{field}'" in err and "inconsistent" in err, err
    assert not (d / "report.html").exists()


def _nan_set(doc: dict) -> None:
    doc["sets"][next(iter(doc["sets"]))]["A"][0][0] = float("nan")


def _wide_K(doc: dict) -> None:
    doc["K"] = [[1.0, 2.0, 3.0]]


@pytest.mark.parametrize("edit", [_nan_set, _wide_K])
@pytest.mark.parametrize("command", ["report", "export"])
def test_a_malformed_design_is_exit_2(command: str, edit: Callable[[dict], None],
                                      simulated: Path, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    d = _forge_json(simulated, tmp_path, "design.json", edit)
    capsys.readouterr()
    code = main([command, str(d)])
    err = capsys.readouterr().err.replace("\n", " ")
    assert code == 2 and "inconsistent" in err and ("sets." in err or "'K'" in err), err


@pytest.mark.parametrize("case", ["runs", "all-nan"])
def test_trajectories_must_match_the_simulation(case: str, simulated: Path, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    d = tmp_path / "forged"
    shutil.copytree(simulated, d)
    with np.load(d / "trajectories.npz") as data:
        arrays = {k: np.asarray(data[k]) for k in data.files}
    if case == "runs":
        arrays = {k: (v[:5] if v.ndim and v.shape[0] == 20 else v) for k, v in arrays.items()}
    else:
        arrays["x"] = np.full_like(arrays["x"], np.nan)
    np.savez_compressed(d / "trajectories.npz", **arrays)
    _reseal(d, "trajectories.npz")
    code, err = _report(capsys, d)
    assert code == 2 and "'x'" in err, err
