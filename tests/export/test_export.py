"""``umpc export``: controller.json (the exact online QP and the explicit law), the Python
reference evaluator and the C99 evaluator reproduce ``simulate``'s inputs."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import umpc
from umpc_cli.cli.app import main
from umpc_cli.core.controllers.export import ReferenceController, from_document

from .conftest import compile_driver, replay

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
DCDC = ROOT / "configs" / "thesis" / "ch4_dcdc.yaml"


def export(tmp: Path, spec: Path, *extra: str) -> dict:
    assert main(["design", str(spec), "-o", str(tmp), "--quiet"]) == 0
    assert main(["export", str(tmp), "--quiet", *extra]) == 0
    return json.loads((tmp / "controller.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def ex31(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    tmp = tmp_path_factory.mktemp("ex31")
    return tmp, export(tmp, EX31, "--format", "c")


@pytest.fixture(scope="module")
def dcdc(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    tmp = tmp_path_factory.mktemp("dcdc")
    return tmp, export(tmp, DCDC, "--format", "c")


def test_controller_json_holds_the_qp_and_the_law(ex31: tuple[Path, dict]) -> None:
    folder, doc = ex31
    assert doc["kind"] == "controller" and doc["method"] == "tube-tvcs"
    assert doc["parameter"] == "x" and set(doc["qp"]) == {"H", "F", "f", "G", "g", "E", "U",
                                                          "V", "u0"}
    import hashlib
    assert doc["design_sha256"] == hashlib.sha256((folder / "design.json").read_bytes()
                                                  ).hexdigest()
    ex = doc["explicit"]
    assert ex["complete"] and ex["count"] == len(ex["regions"]) > 100
    assert ex["enumeration"]["unresolved_facets"] == 0
    assert (folder / "umpc_controller.h").exists() and (folder / "umpc_controller.c").exists()


def _check_partition(doc: dict, samples: int = 4000) -> None:
    """Every feasible parameter (QP solved at random points) lies in a region, whose law
    gives the QP's input."""
    qp, law = from_document(doc)
    ref = ReferenceController(qp, None)
    cols = qp.qp_columns()
    C = np.vstack([np.linalg.lstsq(S[:, cols], s, rcond=None)[0] for S, s in
                   zip(law.S, law.s, strict=True)])
    lo, hi = C.min(axis=0), C.max(axis=0)
    lo, hi = lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo)
    rng = np.random.default_rng(3)
    feasible = 0
    for _ in range(samples):
        p = np.zeros(qp.n_p)
        p[cols] = rng.uniform(lo, hi)
        d = ref._solve(p)
        if d is None:
            continue
        feasible += 1
        from umpc_cli.core.controllers.export import locate
        k = locate(law, p)
        assert k >= 0, p
        u = qp.U @ d + qp.V @ p + qp.u0
        assert np.allclose(law.D[k] @ p + law.e[k], u, atol=1e-6 * (1 + np.abs(u).max()))
    assert feasible > samples // 10


def test_regions_cover_the_feasible_set_ex31(ex31: tuple[Path, dict]) -> None:
    _check_partition(ex31[1], 1500)


def test_regions_cover_the_feasible_set_dcdc(dcdc: tuple[Path, dict]) -> None:
    _check_partition(dcdc[1], 1500)


def _reference(doc: dict, sim: umpc.Simulation, runs: range, explicit: bool = True
               ) -> np.ndarray:
    qp, law = from_document(doc)
    err = 0.0
    for r in runs:
        c = ReferenceController(qp, law if explicit else None)
        c.reset(sim.x[r, 0])
        for k in range(sim.u.shape[1]):
            u, region = c.step(sim.x[r, k])
            assert region >= 0
            err = max(err, float(np.abs(u - sim.u[r, k]).max()))
    return err


def test_c_replays_ex31(ex31: tuple[Path, dict]) -> None:
    folder, doc = ex31
    sim = umpc.simulate(umpc.design(EX31), runs=1000, steps=20, seed=0)
    u, reg = replay(compile_driver(folder), sim.x[:, :-1], 1)
    assert np.all(reg >= 0)
    assert np.abs(u - sim.u).max() <= 1e-9
    assert _reference(doc, sim, range(0, 1000, 10)) <= 1e-9
    assert _reference(doc, sim, range(0, 1000, 100), explicit=False) <= 1e-9  # QP only


def test_c_replays_dcdc(dcdc: tuple[Path, dict]) -> None:
    folder, doc = dcdc
    assert doc["parameter"] == "(x, z)" and doc["nominal"]["initial"] == "z0 = x0"
    sim = umpc.simulate(umpc.design(DCDC))  # the spec's 10⁴ runs × 25 steps
    u, reg = replay(compile_driver(folder), sim.x[:, :-1], 1)
    assert np.all(reg >= 0)
    assert np.abs(u - sim.u).max() <= 1e-9
    assert _reference(doc, sim, range(0, 10_000, 500)) <= 1e-9


def test_c_fallback_outside_the_feasible_set(ex31: tuple[Path, dict]) -> None:
    folder, doc = ex31
    X = np.array([[[99.0, 1.9]], [[0.0, 0.0]]])
    u, reg = replay(compile_driver(folder), X, 1)
    K = np.asarray(doc["fallback"]["V"])
    assert reg[0, 0] == -1 and np.allclose(u[0, 0], K @ X[0, 0])
    assert reg[1, 0] >= 0 and abs(u[1, 0, 0]) < 1e-12  # u(0) = 0


def _rehash(folder: Path) -> None:
    """manifest.json vouching for an edited design.json (else export refuses the edit)."""
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["sets"]["design"]["files"]["design.json"] = hashlib.sha256(
        (folder / "design.json").read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))


def test_refuses_failed_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 0
    path = tmp_path / "design.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["checks"][0]["ok"] = False
    path.write_text(json.dumps(doc), encoding="utf-8")
    _rehash(tmp_path)
    assert main(["export", str(tmp_path)]) == 1
    assert "checks failed" in capsys.readouterr().err
    assert not (tmp_path / "controller.json").exists()


def test_refuses_a_design_json_that_does_not_match_its_spec(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 0
    path = tmp_path / "design.json"
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["K"][0][0] += 1e-3
    path.write_text(json.dumps(doc), encoding="utf-8")
    assert main(["export", str(tmp_path)]) == 2
    assert "does not match manifest.json" in capsys.readouterr().err
    _rehash(tmp_path)
    assert main(["export", str(tmp_path)]) == 2  # the seal of its spec_file is broken
    assert "field 'spec_file'" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--spec", str(EX31)]) == 2
    assert "'K' differs" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--spec", str(DCDC)]) == 2
    err = capsys.readouterr().err  # the DCDC spec under tube-tvcs: fields it would ignore
    assert "is not the one" in err or "does not use controller.normals" in err
    assert main(["export", str(tmp_path), "--format", "pdf"]) == 2
    assert main(["export", str(tmp_path / "nope")]) == 2


def test_methods_without_a_stationary_law(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    dp = tmp_path / "dp"
    doc = export(dp, ROOT / "configs" / "thesis" / "ch6_toy.yaml")
    assert doc["law"] == "table" and "qp" not in doc and doc["tables"]
    capsys.readouterr()
    assert main(["export", str(dp), "--format", "c", "-o", str(tmp_path / "c")]) == 1
    assert "no C evaluator for mwcc-dp's gridded policy tables" in capsys.readouterr().err
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())
    mw = tmp_path / "mw"
    assert main(["design", str(ROOT / "configs" / "thesis" / "ch7_mwps_double_integrator.yaml"),
                 "-o", str(mw), "--quiet"]) == 0
    assert main(["export", str(mw)]) == 2
    assert "no stationary parametric law" in capsys.readouterr().err


def test_schema_validates_the_exports(ex31: tuple[Path, dict], dcdc: tuple[Path, dict],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    assert main(["schema", "--artifact", "controller"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"qp", "explicit", "design_sha256", "parameter"} <= set(schema["properties"])
    for _, doc in (ex31, dcdc):
        jsonschema.Draft202012Validator(schema).validate(doc)
    bad = {**ex31[1], "explicit": {"regions": [{"S": [[1.0, 0.0]], "s": [1.0]}],
                                   "order": "", "complete": True,
                                   "verification": ex31[1]["explicit"]["verification"]}}
    assert not jsonschema.Draft202012Validator(schema).is_valid(bad)


@pytest.mark.slow
def test_ac9_explicit_law_does_not_fit(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    assert main(["design", str(ROOT / "configs" / "thesis" / "ch3_ex2_ac9.yaml"), "-o",
                 str(tmp_path), "--quiet"]) == 0
    # the explicit C the user asked for cannot be written: exit 1 naming why, nothing written
    assert main(["export", str(tmp_path), "--format", "c", "--law", "explicit",
                 "--max-seconds", "10"]) == 1
    err = capsys.readouterr().err
    assert "nothing written (no explicit law)" in err
    assert "enumeration stopped" in err and "exported alone" not in err
    assert not (tmp_path / "umpc_controller.c").exists()
    assert not (tmp_path / "controller.json").exists()
    assert main(["export", str(tmp_path), "--law", "explicit", "--max-seconds", "10"]) == 0
    err = capsys.readouterr().err
    assert "explicit law not exported" in err
    doc = json.loads((tmp_path / "controller.json").read_text(encoding="utf-8"))
    assert doc["explicit"] is None and doc["qp"]["H"] and "stopped" in doc["explicit_omitted"]
    assert doc["implicit"] is None


def test_the_law_is_verified_before_it_is_written(ex31: tuple[Path, dict]) -> None:
    ver = ex31[1]["explicit"]["verification"]
    assert ver["ok"] and [c["name"] for c in ver["checks"]] == [
        "KKT law", "region ⊆ critical region", "coverage", "partition", "law = QP",
        "outside", "samples solved"]
    assert ver["feasible_samples"] >= 1000 and ver["uncovered_fraction_bound"] < 0.01


def test_a_law_failing_its_verification_is_never_written(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """Exit 3 naming the failed check, no controller.json and no C (through the entry
    point): the enumeration is made to drop a defining row of its largest region."""
    import dataclasses

    from umpc_cli.core.solvers import mpqp
    from umpc_cli.pipeline import export as pipeline_export

    real = mpqp.enumerate_regions

    def broken(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        en = real(*args, **kwargs)
        k = int(np.argmax([r.radius for r in en.regions]))
        r = en.regions[k]
        en.regions[k] = dataclasses.replace(r, A=r.A[1:], b=r.b[1:])
        return en

    monkeypatch.setattr(pipeline_export, "enumerate_regions", broken)
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 0
    assert main(["export", str(tmp_path), "--format", "c", "--law", "explicit"]) == 3
    err = capsys.readouterr().err
    assert "verification failed the 'region ⊆ critical region' check" in err
    assert not (tmp_path / "controller.json").exists()
    assert not (tmp_path / "umpc_controller.c").exists()
    # --law auto has the implicit law to fall back on: that is exported, the failed
    # explicit law is not, and the console and controller.json say why
    assert main(["export", str(tmp_path), "--format", "c", "--certify-seconds", "1"]) == 0
    out = capsys.readouterr()
    assert "verification failed the 'region ⊆ critical region' check" in out.out + out.err
    doc = json.loads((tmp_path / "controller.json").read_text(encoding="utf-8"))
    assert doc["explicit"] is None and doc["evaluator"] == "implicit"
    assert "region ⊆ critical region" in doc["explicit_omitted"]


def test_inputs_over_u_by_rounding_are_put_on_the_bound(ex31: tuple[Path, dict]) -> None:
    """controller.json carries U's box; the reference evaluator puts an input over a bound
    by ≤ 1e-9 (1 + |bound|) on it, as simulate does, and leaves a larger excess."""
    qp, law = from_document(ex31[1])
    assert qp.input_box is not None and ex31[1]["input_box"]["upper"] == [1.0]
    ref = ReferenceController(qp, law)
    ref.reset(np.zeros(2))
    from umpc_cli.core.controllers.base import applied_input

    assert applied_input(np.array([1.0 + 5e-10]), qp.input_box)[0] == 1.0
    assert applied_input(np.array([1.0 + 1e-6]), qp.input_box)[0] == 1.0 + 1e-6
    for x in np.random.default_rng(0).uniform([-10, -2], [2, 2], size=(300, 2)):
        u, k = ref.step(x)
        if k >= 0:
            assert -1.0 <= u[0] <= 1.0
