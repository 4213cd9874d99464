"""``simulation.x0`` as a law of initial states: the spec accepts exactly the documented
forms (else exit 2 naming simulation.x0), design checks the whole support (exit 1 naming the
offending vertex or sample), certificates and simulations are about x₀ ~ D, every mission
drawing its own x₀ (independent of the chunk size), and a point x₀ is what it was."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from tests.cli import run
from umpc_cli.artifacts.identity import fingerprint, problem_identity
from umpc_cli.core.initial_state import UniformBox, initial_states
from umpc_cli.core.seeding import DISTURBANCE_STREAM, run_generator
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "configs" / "examples" / "mwps_double_integrator_x0_box.yaml"
CH7 = ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
BOX = "{uniform: {box: {lower: [-8.5, -0.5], upper: [-7.5, 0.5]}}}"


def with_x0(tmp_path: Path, x0: str, base: Path = EXAMPLE, extra: str = "") -> Path:
    text = base.read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if not ln.startswith("  x0:")]
    i = lines.index("simulation:")
    lines.insert(i + 1, f"  x0: {x0}")
    out = tmp_path / "spec.yaml"
    out.write_text("\n".join(lines) + "\n" + extra, encoding="utf-8")
    return out


@pytest.mark.parametrize(("x0", "needle"), [
    ("{gaussian: {mean: [0, 0]}}", "got gaussian"),
    ("{}", "got an empty mapping"),
    ("{uniform: {box: {lower: [0, 0], upper: [1, 1]}}, samples: {file: a.npy}}",
     "got uniform, samples"),
    ("{uniform: {ellipsoid: {shape: {eye: 2}}}}", "need a polytopic set"),
    ("{uniform: {ball: {norm: 2, radius: 1}}}", "need a polytopic set"),
    ("{uniform: {box: {lower: [-9, -1], upper: [.inf, 1]}}}", "must be bounded"),
    ("{uniform: {box: {lower: [-9], upper: [-8]}}}", "expected 2 entries"),
    ("{uniform: {polytope: {A: [[1, 0], [0, 1]], b: [1, 1]}}}", "must be bounded"),
    ("{uniform: {polytope: {A: [[1, 0], [-1, 0], [0, 1], [0, -1], [1, -1], [-1, 1]], "
     "b: [1, 1, 1, 1, 1.0e-4, 1.0e-4]}}}", "bounding box"),
    ("{uniform: {vertices: [[0, 0], [1, 1], [2, 2]]}}", "full-dimensional"),
    ("{samples: {file: missing.npy}}", "does not exist"),
    ("{samples: {file: x0.txt}}", "must match"),
    ("{samples: {file: wrong_n.npy}}", "expected shape (samples, 2) or (2,)"),
    ("{samples: {file: nan.npy}}", "NaN"),
    ("{samples: {file: ../outside.npy}}", "inside the spec's folder"),
    ("{uniform: [1, 2]}", "simulation.x0.uniform"),
])
def test_bad_x0_laws_are_exit_2_naming_simulation_x0(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], x0: str, needle: str) -> None:
    np.save(tmp_path / "wrong_n.npy", np.zeros((4, 3)))
    np.save(tmp_path / "nan.npy", np.array([[0.0, np.nan]]))
    code, _, err = run(capsys, "validate", with_x0(tmp_path, x0))
    assert code == 2, err
    assert "simulation.x0" in err and needle in err, err
    assert "Traceback" not in err


def test_mwcc_dp_refuses_a_law_of_x0_with_exit_2(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    dp = ROOT / "configs" / "thesis" / "ch6_toy.yaml"
    text = dp.read_text(encoding="utf-8")
    x0 = next(ln for ln in text.splitlines() if ln.strip().startswith("x0:"))
    p = tmp_path / "dp.yaml"
    p.write_text(text.replace(x0, "  x0: {uniform: {box: {lower: [0.0], upper: [0.1]}}}"),
                 encoding="utf-8")
    code, _, err = run(capsys, "validate", p)
    assert code == 2 and "simulation.x0" in err and "mwcc-dp designs its policy" in err, err
    # and through --method, past the spec checks
    code, _, err = run(capsys, "design", with_x0(tmp_path, BOX), "--method", "mwcc-dp",
                       "-o", tmp_path / "o")
    assert code == 2 and "mwcc-dp designs its policy for one initial state" in err, err


@pytest.mark.parametrize("x0", [
    BOX,
    "{uniform: {polytope: {A: [[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1]], "
    "b: [-7.5, 8.5, 0.5, 0.5, -7.5]}}}",
    "{uniform: {vertices: [[-8.5, -0.5], [-7.5, -0.5], [-8, 0.5]]}}",
    "{uniform: {ball: {norm: inf, radius: 0.5, center: [-8, 0]}}}",
    "{samples: {file: x0.npy}}",
    "{samples: {file: one.npy}}",
])
def test_good_x0_laws_validate(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               x0: str) -> None:
    np.save(tmp_path / "x0.npy", np.array([[-8.0, 0.0], [-8.2, 0.1], [-7.9, -0.2]]))
    np.save(tmp_path / "one.npy", np.array([-8.0, 0.1]))
    code, out, err = run(capsys, "validate", with_x0(tmp_path, x0))
    assert code == 0, err
    assert "x₀ ~ uniform on" in out + err or "x₀ drawn with replacement" in out + err


def test_design_checks_the_whole_box_in_X(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    ok = with_x0(tmp_path, BOX)
    code, _, err = run(capsys, "design", ok, "-o", tmp_path / "ok")
    assert code == 0, err
    checks = {c["name"]: c for c in json.loads((tmp_path / "ok" / "design.json").read_text())[
        "checks"]}
    assert checks["supp x₀ ⊆ 𝕏 (state constraints)"]["value"] == pytest.approx(1.5)
    assert checks["online problem feasible on supp x₀"]["ok"] is True
    assert "all 4 extreme points" in checks["online problem feasible on supp x₀"]["detail"]
    # a box reaching past x1 ≥ −10 by 0.25 (its vertices (−10.25, ±0.5) are outside)
    bad = with_x0(tmp_path, "{uniform: {box: {lower: [-10.25, -0.5], upper: [-7.5, 0.5]}}}")
    code, _, err = run(capsys, "design", bad, "-o", tmp_path / "bad")
    assert code == 1
    assert "supp x₀ ⊆ 𝕏" in err and "violated by 0.25" in err and "-10.25" in err, err


def test_design_names_the_sample_row_outside_X(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    rows = np.array([[-8.0, 0.0], [-8.2, 0.1], [-7.9, -0.2], [-8.0, 2.5], [-8.1, 0.0]])
    np.save(tmp_path / "x0.npy", rows)
    code, _, err = run(capsys, "design", with_x0(tmp_path, "{samples: {file: x0.npy}}"),
                       "-o", tmp_path / "o")
    assert code == 1 and "violated by 0.5" in err and "sample row 3" in err, err


def test_design_names_the_infeasible_vertex(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Ex. 3.1's tube MPC: the box [48, 60] × [−9, −8] lies in 𝕏 and holds the thesis's
    feasible x₀ = (48.5, −8.4), but 3 of its vertices are outside the online problem's
    feasible set."""
    p = with_x0(tmp_path, "{uniform: {box: {lower: [48, -9], upper: [60, -8]}}}", base=EX31)
    code, _, err = run(capsys, "design", p, "-o", tmp_path / "o")
    assert code == 1 and "online problem feasible on supp x₀" in err, err
    assert "vertex 0 of the box x0 = [48, -9]" in err and "3 of the 4" in err, err
    checks = {c["name"]: c for c in json.loads((tmp_path / "o" / "design.json").read_text())[
        "checks"]}
    assert checks["supp x₀ ⊆ 𝕏 (state constraints)"]["ok"] is True
    inner = with_x0(tmp_path, "{uniform: {box: {lower: [48.4, -8.5], upper: [48.6, -8.3]}}}",
                    base=EX31)
    code, _, err = run(capsys, "design", inner, "-o", tmp_path / "i")
    assert code == 0, err


def _cert(path: Path) -> dict:
    return json.loads(path.read_text())


def test_verify_mwps_certifies_for_x0_drawn_from_a_box(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "verify-mwps", EXAMPLE, "--missions", "4000",
                         "-o", tmp_path / "box")
    assert code == 0, err
    assert "certified for x₀ ~ uniform on the box [-8.5, -7.5] × [-0.5, 0.5]" in out + err
    d = _cert(tmp_path / "box" / "certificate.json")
    assert d["certifies"]["x0"] == {"uniform": {"box": {"lower": [-8.5, -0.5],
                                                        "upper": [-7.5, 0.5]}}}
    assert d["certifies"]["inputs_sha256"] == {}
    assert d["missions"] == 4000 and d["decision"] == "certified"
    # the same spec at the point x₀ = [-8, 0] is another probability space, said so
    code, out, _ = run(capsys, "verify-mwps", CH7, "--missions", "4000", "-o", tmp_path / "pt")
    p = _cert(tmp_path / "pt" / "certificate.json")
    assert code == 0 and p["certifies"]["x0"] == [-8, 0] and "uniform" not in out


def test_samples_law_records_file_rows_and_sha256(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    rows = np.random.default_rng(1).uniform([-8.5, -0.5], [-7.5, 0.5], size=(50, 2))
    np.save(tmp_path / "x0.npy", rows)
    spec = with_x0(tmp_path, "{samples: {file: x0.npy}}")
    code, _, err = run(capsys, "verify-mwps", spec, "--missions", "2000", "-o", tmp_path / "c")
    assert code == 0, err
    d = _cert(tmp_path / "c" / "certificate.json")
    assert d["certifies"]["x0"] == {"samples": {"file": "x0.npy", "rows": 50}}
    sha = hashlib.sha256((tmp_path / "x0.npy").read_bytes()).hexdigest()
    assert d["certifies"]["inputs_sha256"] == {"x0.npy": sha}
    code, _, err = run(capsys, "simulate", spec, "--runs", "300", "--steps", "3",
                       "-o", tmp_path / "s")
    assert code == 0, err
    x0s = np.load(tmp_path / "s" / "trajectories.npz")["x"][:, 0]
    assert all((rows == r).all(axis=1).any() for r in x0s)  # every x₀ is a sample row
    assert len({tuple(r) for r in x0s}) > 40  # with replacement, most rows met
    assert json.loads((tmp_path / "s" / "simulation.json").read_text())["x0"] == {
        "samples": {"file": "x0.npy", "rows": 50}}
    code, _, err = run(capsys, "report", tmp_path / "s")
    assert code == 0, err


def test_certificate_does_not_depend_on_the_chunk_size(tmp_path: Path) -> None:
    from umpc_cli.pipeline.certify import run_certificate

    def progress(*_a: object):  # noqa: ANN202
        from contextlib import nullcontext
        return nullcontext(lambda _k: None)

    docs = []
    for chunk in (2000, 700):
        r = run_certificate(EXAMPLE, tmp_path / f"c{chunk}", missions="3000", confidence=0.99,
                            threshold=None, seed=None, method=None, chunk=chunk,
                            progress=progress)
        docs.append({k: r.document[k] for k in ("missions", "successes", "lower_bound",
                                                "stagewise", "certifies")})
    assert docs[0] == docs[1]


def test_simulate_draws_each_run_from_its_own_stream(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "simulate", EXAMPLE, "--runs", "1500", "--steps", "4",
                       "-o", tmp_path / "s")
    assert code == 0, err
    x0s = np.load(tmp_path / "s" / "trajectories.npz")["x"][:, 0]
    law = UniformBox(np.array([-8.5, -0.5]), np.array([-7.5, 0.5]))
    assert np.array_equal(x0s, initial_states(law, 0, 0, 1500))  # 2 chunks of 1000 runs
    assert np.all((x0s >= law.lower) & (x0s <= law.upper))
    doc = json.loads((tmp_path / "s" / "simulation.json").read_text())
    assert doc["x0"] == {"uniform": {"box": {"lower": [-8.5, -0.5], "upper": [-7.5, 0.5]}}}
    code, _, err = run(capsys, "report", tmp_path / "s")
    assert code == 0, err


def test_a_point_x0_is_unchanged(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A point draws no x₀ stream: x[:, 0] is x₀, w is run i's disturbance stream as before,
    and the resume key of a point problem has no trace of the new field."""
    code, _, err = run(capsys, "simulate", EX31, "--runs", "60", "--steps", "6",
                       "-o", tmp_path / "s")
    assert code == 0, err
    t = np.load(tmp_path / "s" / "trajectories.npz")
    assert np.array_equal(t["x"][:, 0], np.tile([48.5, -8.4], (60, 1)))
    # w bitwise as umpc wrote it before laws of x₀ existed (measured on main at 4436170)
    assert hashlib.sha256(np.ascontiguousarray(t["w"]).tobytes()).hexdigest()[:16] == \
        "2b9ec5aa6f25149a"
    w0 = load_problem(EX31).distribution.sample(run_generator(0, 0, DISTURBANCE_STREAM), 6)
    assert np.array_equal(t["w"][0], w0)
    p = load_problem(EX31)
    assert p.initial_state is None
    import dataclasses

    fields = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)
              if f.name not in ("budget", "initial_state", "reference")}
    assert problem_identity(p) == fingerprint(fields)


def test_another_law_is_another_resume_key(tmp_path: Path) -> None:
    a = load_problem(with_x0(tmp_path, BOX))
    b = load_problem(with_x0(tmp_path, "{uniform: {box: {lower: [-8.5, -0.5], "
                                       "upper: [-7.5, 0.4]}}}"))
    c = load_problem(CH7)
    assert len({problem_identity(a), problem_identity(b), problem_identity(c)}) == 3


def test_verify_mwps_refuses_a_law_partly_outside_X(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """x₁..x_N̄ are what a mission tests; a set of initial states reaching outside 𝕏 is
    still refused before any mission (exit 1), as design refuses it."""
    bad = with_x0(tmp_path, "{uniform: {box: {lower: [-10.25, -0.5], upper: [-7.5, 0.5]}}}")
    code, _, err = run(capsys, "verify-mwps", bad, "--missions", "500", "-o", tmp_path / "c")
    assert code == 1 and "supp x₀ ⊆ 𝕏" in err and "violated by 0.25" in err, err
    assert not (tmp_path / "c" / "certificate.json").exists()
    import umpc

    d = umpc.design(umpc.load_spec(bad))
    with pytest.raises(umpc.errors.AssumptionError, match="supp x₀ ⊆ 𝕏"):
        umpc.verify_mwps(d, missions=500)


def test_simulated_x0_draws_do_not_depend_on_the_chunk_size(tmp_path: Path) -> None:
    from contextlib import nullcontext

    from umpc_cli.pipeline.stages import run_simulation

    def progress(*_a: object):  # noqa: ANN202
        return nullcontext(lambda _k: None)

    xs = []
    for chunk in (1000, 300):
        r = run_simulation(EXAMPLE, tmp_path / f"s{chunk}", method=None, runs=1100, steps=3,
                           seed=None, disturbance=None, progress=progress, chunk=chunk)
        xs.append(np.load(r.out / "trajectories.npz")["x"])
    assert np.array_equal(xs[0][:, 0], xs[1][:, 0])  # the draws: bitwise
    # the states after: as for a point x₀, batched QP solves agree to rounding (README)
    assert np.allclose(xs[0], xs[1], rtol=0, atol=1e-9)
    assert len(np.unique(xs[0][:, 0], axis=0)) == 1100
