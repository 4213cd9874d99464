"""QA of laws of initial states as a user meets them: odd but well-formed inputs get one
clear message and the contract's exit code (2 bad input, 1 negative answer), never an
internal error or a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.cli import run
from tests.cli.test_x0_laws import with_x0


def _circle_polytope(m: int, centre: tuple[float, float], r: float) -> str:
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    A = np.c_[np.cos(t), np.sin(t)].round(6)
    b = (r + A @ np.array(centre)).round(6)
    return json.dumps({"uniform": {"polytope": {"A": A.tolist(), "b": b.tolist()}}})


def test_a_polytope_of_x0_with_thousands_of_facets_is_exit_2_not_an_internal_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # 5000 facets in 2-D: more vertices than the documented 4096, so exit 2 naming
    # simulation.x0 (it was exit 3, MemoryError of 465 GiB in the pairwise 2-D vertices)
    code, _, err = run(capsys, "validate", with_x0(tmp_path, _circle_polytope(5000, (-8, 0), 0.3)))
    assert code == 2, err
    assert "simulation.x0" in err and "Traceback" not in err and "MemoryError" not in err, err


def test_an_internal_error_is_one_short_message(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    # Dask's 'Could not serialize object' carried the repr of the whole design (~50 kB of
    # arrays) into the one-line error; the console message keeps its head, --debug the rest
    import umpc_cli.spec

    def boom(*_: object, **__: object) -> None:
        raise TypeError("Could not serialize object of type X", "X(" + "a" * 100_000 + ")")

    monkeypatch.setattr(umpc_cli.spec, "load_problem", boom)
    spec = with_x0(tmp_path, "[-8, 0]")
    code, _, err = run(capsys, "validate", spec)
    assert code == 3, err
    assert "InternalError" in err and "Could not serialize object of type X" in err, err
    assert "--debug" in err and len(err) < 1500, len(err)
    code, out, err = run(capsys, "validate", spec, "--json")
    doc = json.loads(out)
    assert doc["exit_code"] == 3 and len(doc["error"]["message"]) < 1500


def test_an_infeasible_x0_is_written_as_a_vector_not_numpys_repr(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.cli.test_x0_laws import EX31

    code, _, err = run(capsys, "design", with_x0(tmp_path, "[48, -9.5]", base=EX31),
                       "-o", tmp_path / "p")
    assert code == 1 and "x0 = [48, -9.5] (x1 = 48, x2 = -9.5)" in err, err
    law = "{uniform: {box: {lower: [48, -9.5], upper: [50, -8]}}}"
    code, _, err = run(capsys, "simulate", with_x0(tmp_path, law, base=EX31),
                       "-o", tmp_path / "b", "--runs", "5")
    assert code == 1 and "vertex 0 of the box x0 = [48, -9.5] (x1 = 48" in err, err


SIX = """version: 1
name: six-states
system:
  A: [[1, 0.2, 0, 0, 0, 0], [0, 1, 0.02, 0, 0, 0], [0, 0, 1, 0.2, 0, 0],
      [0, 0, 0, 1, 0.02, 0], [0, 0, 0, 0, 1, 0.2], [0, 0, 0, 0, 0, 1]]
  B: [[0.02, 0, 0], [0.2, 0, 0], [0, 0.02, 0], [0, 0.2, 0], [0, 0, 0.02], [0, 0, 0.2]]
constraints:
  state: {box: {lower: [-2, -1, -2, -1, -2, -1], upper: [2, 1, 2, 1, 2, 1]}}
  input: {box: {lower: [-1, -1, -1], upper: [1, 1, 1]}}
disturbance:
  set: {box: {lower: [-0.01, -0.01, -0.01, -0.01, -0.01, -0.01],
              upper: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]}}
  distribution: {type: uniform}
cost: {Q: {eye: 6, scale: 1}, R: {eye: 3, scale: 0.1}}
horizon: 8
controller: {method: tube-tvcs}
simulation: {x0: {samples: {file: x0.npy}}, steps: 5, runs: 20, seed: 3}
"""


def test_samples_in_six_dimensions_check_every_row_in_blocks(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rng = np.random.default_rng(0)
    rows = np.array([0.75, 0, -0.75, 0, 1.25, 0]) + 0.1 * rng.uniform(-1, 1, (5000, 6))
    (tmp_path / "spec.yaml").write_text(SIX, encoding="utf-8")
    np.save(tmp_path / "x0.npy", rows)
    code, _, err = run(capsys, "design", tmp_path / "spec.yaml", "-o", tmp_path / "a")
    assert code == 0, err
    checks = {c["name"]: c for c in json.loads((tmp_path / "a" / "design.json").read_text())[
        "checks"]}
    detail = checks["online problem feasible on supp x₀"]["detail"]
    assert "all 5000 sample rows (every extreme point of supp x₀ is one)" in detail, detail
    rows[4500] = [1.95, 0.99, 0, 0, 0, 0]  # inside 𝕏, but it cannot stop before x1 = 2
    np.save(tmp_path / "x0.npy", rows)
    code, _, err = run(capsys, "design", tmp_path / "spec.yaml", "-o", tmp_path / "b")
    assert code == 1 and "sample row 4500 x0 = [1.95, 0.99, 0, 0, 0, 0]" in err, err
    assert "1 of the 5000 sample rows" in err, err


def test_the_vertex_outside_X_is_written_as_a_vector(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    law = "{uniform: {box: {lower: [-11, -0.5], upper: [-7.5, 0.5]}}}"
    code, _, err = run(capsys, "design", with_x0(tmp_path, law), "-o", tmp_path / "o")
    assert code == 1 and "violated by 1 on the support, e.g. at vertex 0 of the box " \
        "[-11, -0.5]" in err, err


def test_a_flat_box_fixes_its_coordinate_as_the_readme_says(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    law = "{uniform: {box: {lower: [-8.5, -0.5], upper: [-8.5, 0.5]}}}"
    code, _, err = run(capsys, "simulate", with_x0(tmp_path, law), "-o", tmp_path / "o",
                       "--runs", "50", "--steps", "2")
    assert code == 0, err
    x0 = np.load(tmp_path / "o" / "trajectories.npz")["x"][:, 0]
    assert np.all(x0[:, 0] == -8.5) and np.ptp(x0[:, 1]) > 0.5
    flat = "{uniform: {vertices: [[-8.5, -0.5], [-8.5, 0.5]]}}"  # the same segment
    code, _, err = run(capsys, "validate", with_x0(tmp_path, flat))
    assert code == 2 and "full-dimensional" in err, err


def test_a_box_of_x0_reads_as_a_product_of_intervals(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # "[[-8.5, -0.5], [-7.5, 0.5]]" read as two points (or a matrix); the console and the
    # report now write the same interval product
    from tests.cli.test_x0_laws import EXAMPLE

    out = tmp_path / "o"
    code, stdout, err = run(capsys, "verify-mwps", EXAMPLE, "--missions", "200", "-o", out)
    assert code == 0, err
    assert "certified for x₀ ~ uniform on the box [-8.5, -7.5] × [-0.5, 0.5]" in stdout + err
    code, _, err = run(capsys, "report", out)
    assert code == 0, err
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "x₀ ~ uniform on the box [-8.5, -7.5] × [-0.5, 0.5]" in html
