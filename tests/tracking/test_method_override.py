"""``--method`` decides which fields are used (issue 20, bug a): the spec's own method does
not refuse a field the method actually run reads, and a field the override does not read
is refused even when the spec's own method reads it."""

from __future__ import annotations

from pathlib import Path

from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
TEXT = (ROOT / "configs" / "examples" / "dc_motor_tracking.yaml").read_text()
CHANCE = "controller:\n  method: {}\n  chance: {{state_risk: 0.1}}\n"


def _spec(tmp_path: Path, method: str, chance: bool = False) -> Path:
    text = TEXT.replace("controller:\n  method: tube-rigid\n",
                        CHANCE.format(method) if chance else f"controller:\n  method: {method}\n")
    p = tmp_path / "motor.yaml"
    p.write_text(text)
    return p


def test_a_field_of_the_override_is_accepted(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """controller.chance is smpc-ppi's: a tube-rigid spec carrying it runs as smpc-ppi."""
    spec = _spec(tmp_path, "tube-rigid", chance=True)
    text = spec.read_text().split("reference:\n  r:")[0] + "simulation: {x0: [0, 0]}\n"
    spec.write_text(text)
    assert main(["validate", str(spec)]) == 2  # its own method does not read it
    assert "controller.chance" in capsys.readouterr().err
    assert main(["validate", str(spec), "--method", "smpc-ppi"]) == 0, capsys.readouterr().err


def test_a_field_the_override_does_not_use_is_refused(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """A smpc-ppi spec with controller.chance: valid as itself, refused with --method
    tube-rigid (the field would be ignored), naming the override and nothing written."""
    spec = _spec(tmp_path, "smpc-ppi", chance=True)
    text = spec.read_text().split("reference:\n  r:")[0] + "simulation: {x0: [0, 0]}\n"
    spec.write_text(text)
    assert main(["validate", str(spec)]) == 0, capsys.readouterr().err
    out = tmp_path / "o"
    assert main(["simulate", str(spec), "--method", "tube-rigid", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "controller.chance" in err and "tube-rigid (--method)" in err, err
    assert "Traceback" not in err and not (out / "simulation.json").exists()


def test_reference_runs_with_a_tracking_override(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """A spec whose own method refuses `reference` simulates with --method nominal."""
    spec = _spec(tmp_path, "smpc-mwps")
    spec.write_text(spec.read_text().replace("  steps: 200\n", "  steps: 40\n")
                    .replace("{step: 100, r: [-0.5]}", "{step: 20, r: [-0.5]}"))
    assert main(["validate", str(spec)]) == 2
    assert "reference" in capsys.readouterr().err
    out = tmp_path / "o"
    assert main(["simulate", str(spec), "--method", "nominal", "--runs", "2", "-o", str(out),
                 "-q"]) == 0, capsys.readouterr().err
    assert (out / "simulation.json").exists()


# --- the same through the Python API: a umpc.Spec is checked for the method that runs ------

def _no_reference(path: Path) -> Path:
    path.write_text(path.read_text().split("reference:\n  r:")[0] + "simulation: {x0: [0, 0]}\n")
    return path


def test_api_spec_carries_a_field_of_the_override(tmp_path: Path) -> None:
    """A tube-rigid spec with controller.chance (smpc-ppi's field): umpc.load_spec and
    umpc.Spec.from_dict accept it, design(spec) as tube-rigid refuses it, naming the field,
    design(spec, method="smpc-ppi") runs."""
    import pytest

    import umpc

    path = _no_reference(_spec(tmp_path, "tube-rigid", chance=True))
    from_file = umpc.load_spec(path)
    from_dict = umpc.Spec.from_dict(from_file.data, folder=tmp_path)
    for spec in (from_file, from_dict):
        with pytest.raises(umpc.errors.SpecError, match="controller.chance"):
            umpc.design(spec)
        d = umpc.design(spec, method="smpc-ppi")
        assert d.ok and d.method == "smpc-ppi"


def test_api_spec_refuses_a_field_the_override_does_not_use(tmp_path: Path) -> None:
    """A smpc-ppi spec with controller.chance: designs as itself, refused with
    method="tube-rigid" (the field would be ignored), the override named, from a file and
    from a dict alike; the simulate entry point says the same."""
    import pytest

    import umpc

    path = _no_reference(_spec(tmp_path, "smpc-ppi", chance=True))
    from_file = umpc.load_spec(path)
    from_dict = umpc.Spec.from_dict(from_file.data, folder=tmp_path)
    for spec in (from_file, from_dict):
        assert umpc.design(spec).ok
        with pytest.raises(umpc.errors.SpecError,
                           match=r"controller\.chance.*tube-rigid \(method=\)|"
                                 r"tube-rigid \(method=\).*controller\.chance"):
            umpc.design(spec, method="tube-rigid")
        with pytest.raises(umpc.errors.SpecError, match="controller.chance"):
            umpc.simulate(spec, method="tube-rigid", runs=1, steps=2)
