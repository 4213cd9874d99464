"""Artifact schemas: every artifact the CLI writes validates against its published JSON
Schema (jsonschema, draft 2020-12) and through the pydantic model; broken documents fail
both, with the field path in the message."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from umpc_cli.errors import ArtifactError
from umpc_cli.report import schemas

from . import EX1, ch7_certificate, cli, ex1_artifacts, ex1_comparison

FILES = {"design": "design.json", "simulation": "simulation.json",
         "comparison": "comparison.json", "certificate": "certificate.json"}


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """One artifact of each kind, written by the real CLI."""
    ex1 = ex1_comparison(ex1_artifacts(tmp_path_factory.mktemp("ex1"), runs=50), runs=10)
    ch7 = ch7_certificate(tmp_path_factory.mktemp("ch7"), missions=200)
    docs = {k: json.loads((ex1 / f).read_text()) for k, f in FILES.items() if k != "certificate"}
    docs["certificate"] = json.loads((ch7 / "certificate.json").read_text())
    assert cli("export", ex1, "--max-regions", "1", "--certify-seconds", "1", "--quiet") == 0
    docs["controller"] = json.loads((ex1 / "controller.json").read_text())
    return docs


@pytest.mark.parametrize("kind", schemas.KINDS)
def test_written_artifacts_match_their_schema(written: dict[str, dict], kind: str) -> None:
    schema = schemas.artifact_schema(kind)
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(written[kind])
    assert schemas.validate_document(kind, written[kind]) is written[kind]


@pytest.mark.parametrize("kind", schemas.KINDS)
def test_removing_any_required_field_fails_both_validators(written: dict[str, dict],
                                                           kind: str) -> None:
    schema = schemas.artifact_schema(kind)
    validator = jsonschema.Draft202012Validator(schema)
    required = schema["required"]
    assert {"umpc_version", "kind", "spec_name", "spec_sha256", "method", "created"} <= set(
        required)
    for key in required:
        doc = copy.deepcopy(written[kind])
        del doc[key]
        assert not validator.is_valid(doc), key
        with pytest.raises(ArtifactError, match=key):
            schemas.validate_document(kind, doc)


def test_schema_is_versioned_and_names_the_kind() -> None:
    for kind in schemas.KINDS:
        s = schemas.artifact_schema(kind)
        assert s["$id"] == f"urn:umpc:artifact:{kind}:v{schemas.SCHEMA_VERSION}"
        assert s["x-umpc-schema-version"] == schemas.SCHEMA_VERSION
    assert schemas.artifact_schema("mwps-certificate") == schemas.artifact_schema("certificate")
    assert set(schemas.KINDS) == {"design", "simulation", "comparison", "certificate",
                                  "controller"}
    with pytest.raises(KeyError):
        schemas.artifact_schema("spec")


def test_wrong_types_are_reported_with_their_path(written: dict[str, dict]) -> None:
    doc = copy.deepcopy(written["design"])
    doc["checks"][1]["ok"] = "yes"
    doc["sets"]["X_f"]["b"] = doc["sets"]["X_f"]["b"][:-1]
    with pytest.raises(ArtifactError) as exc:
        schemas.validate_document("design", doc, source="out/design.json")
    msg = exc.value.message
    assert msg.startswith("out/design.json")
    assert "checks.1.ok" in msg and "sets.X_f" in msg
    assert not jsonschema.Draft202012Validator(schemas.artifact_schema("design")).is_valid(
        {**doc, "checks": [{"name": "x", "ok": "yes", "detail": ""}]})


def test_extra_fields_are_allowed_and_kind_must_match(written: dict[str, dict]) -> None:
    doc = {**written["simulation"], "my_method_extra": {"anything": [1, 2]}}
    assert schemas.validate_document("simulation", doc) is doc
    with pytest.raises(ArtifactError, match="kind"):
        schemas.validate_document("design", written["simulation"])
    with pytest.raises(ArtifactError, match="unknown artifact kind"):
        schemas.validate_document("nope", doc)


def test_simulation_rates_are_per_step_probabilities(written: dict[str, dict]) -> None:
    doc = copy.deepcopy(written["simulation"])
    doc["state_violation_rate"] = doc["state_violation_rate"][:-1]
    with pytest.raises(ArtifactError, match="expected steps"):
        schemas.validate_document("simulation", doc)
    doc = copy.deepcopy(written["simulation"])
    doc["input_violation_rate"][0] = 1.5
    with pytest.raises(ArtifactError, match=r"\[0, 1\]"):
        schemas.validate_document("simulation", doc)


def test_certificate_verdict_must_follow_from_the_bound(written: dict[str, dict]) -> None:
    doc = copy.deepcopy(written["certificate"])
    assert doc["certified"] == (doc["lower_bound"] >= doc["threshold"])
    doc["certified"] = not doc["certified"]
    with pytest.raises(ArtifactError, match="certified"):
        schemas.validate_document("mwps-certificate", doc)
    doc = copy.deepcopy(written["certificate"])
    doc["successes"] = doc["missions"] + 1
    with pytest.raises(ArtifactError, match="successes"):
        schemas.validate_document("certificate", doc)


def test_numpy_documents_validate_before_writing() -> None:
    from umpc_cli.pipeline.stages import make_design
    from umpc_cli.report.documents import design_document
    from umpc_cli.spec import load_problem

    doc = design_document(make_design(load_problem(EX1)))
    assert isinstance(doc["tightening"]["f"], np.ndarray)
    assert schemas.validate_document("design", doc) is doc
    doc["qp_size"]["variables"] = np.float64(32.5)
    with pytest.raises(ArtifactError, match="qp_size.variables"):
        schemas.validate_document("design", doc)


def test_schema_command_prints_the_artifact_schema(capsys: pytest.CaptureFixture[str]) -> None:
    for name in schemas.KINDS:
        assert cli("schema", "--artifact", name) == 0
        assert json.loads(capsys.readouterr().out) == schemas.artifact_schema(name)
    assert cli("schema", "--artifact", "bogus") == 2
    assert "design, simulation, comparison, certificate" in capsys.readouterr().err


def test_mwcc_dp_design_needs_dp(written: dict[str, dict]) -> None:
    doc = {**copy.deepcopy(written["design"]), "method": "mwcc-dp"}
    assert not jsonschema.Draft202012Validator(schemas.artifact_schema("design")).is_valid(doc)
    with pytest.raises(ArtifactError, match="dp"):
        schemas.validate_document("design", doc)
    doc["dp"] = {"grid": {"states": [3, 3]}, "discretization_error": 0.0,
                 "policies": {"lp": {"cost": 1.0, "mwps": 0.9}}}
    schemas.validate_document("design", doc)


def test_files_map_every_kind() -> None:
    assert set(schemas.FILES) == set(schemas.KINDS)
    assert all(Path(f).suffix == ".json" for f in schemas.FILES.values())


def _undocumented(node: object, path: str) -> list[str]:
    """Paths of schema properties without a description (recursing into nested objects)."""
    out: list[str] = []
    if isinstance(node, dict):
        for name, sub in (node.get("properties") or {}).items():
            if not (isinstance(sub, dict) and sub.get("description")):
                out.append(f"{path}.{name}")
            out += _undocumented(sub, f"{path}.{name}")
        for key in ("items", "additionalProperties"):
            out += _undocumented(node.get(key), f"{path}[]")
        for key in ("anyOf", "allOf", "oneOf"):
            for sub in node.get(key) or []:
                out += _undocumented(sub, path)
        for name, sub in (node.get("$defs") or {}).items():
            out += _undocumented(sub, f"$defs.{name}")
    return out


@pytest.mark.parametrize("name", schemas.SCHEMA_NAMES)
def test_every_artifact_field_is_described(name: str) -> None:
    schema = schemas.artifact_schema(name)
    assert schema["$id"].endswith(f":{name}:v{schemas.SCHEMA_VERSION}")
    assert _undocumented(schema, name) == []


def test_the_check_finds_an_undocumented_field() -> None:
    schema = schemas.artifact_schema("design")
    del schema["properties"]["K"]["description"]
    assert _undocumented(schema, "design") == ["design.K"]


def test_trajectories_npz_matches_its_schema(tmp_path: Path) -> None:
    folder = ex1_artifacts(tmp_path, runs=5)
    schema = schemas.artifact_schema("trajectories")
    props = schema["properties"]
    with np.load(folder / "trajectories.npz") as data:
        files = set(data.files)
        assert set(schema["required"]) <= files <= set(props)
        R, T1, n = data["x"].shape
        sizes = {"R": R, "T+1": T1, "T": T1 - 1, "n": n, "m": data["u"].shape[2],
                 "N+1": 11}
        for name in files:
            arr, spec = data[name], props[name]
            assert arr.dtype == np.dtype(spec["x-dtype"]), name
            assert list(arr.shape) == [sizes[a] for a in spec["x-shape"]], name


def test_spec_schema_has_an_id(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli("schema") == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["$id"] == "urn:umpc:spec:v1"
    jsonschema.Draft202012Validator.check_schema(schema)


def test_every_config_passes_the_spec_schema_a_typo_does_not() -> None:
    """What an editor with the yaml-language-server does (docs/schemas.md)."""
    import yaml

    from umpc_cli.spec import spec_json_schema

    validator = jsonschema.Draft202012Validator(spec_json_schema())
    configs = sorted((EX1.parents[1]).rglob("*.yaml"))
    assert len(configs) >= 10
    for path in configs:
        assert list(validator.iter_errors(yaml.safe_load(path.read_text()))) == [], path
    bad = yaml.safe_load(EX1.read_text())
    bad["horizn"] = bad.pop("horizon")
    assert list(validator.iter_errors(bad))
