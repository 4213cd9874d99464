"""The design's x₀ check covers the QP that runs (issue 20): with a reference, smpc-ppi and
smpc-prs run the tracking QP (θ, Ω_λ), whose stage 0 needs x₀ ∈ Z for smpc-ppi, where the
regulation QP (4.24) constrains z only for t ≥ 1. An x₀ the tracking QP refuses fails the
design as an x₀ the regulation QP refuses does (exit 1, the check named), not as
infeasible steps later."""

from __future__ import annotations

from pathlib import Path

import pytest

import umpc
from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
TEXT = (ROOT / "configs" / "examples" / "dc_motor_tracking.yaml").read_text()


def _spec(tmp_path: Path, method: str, x0: str, reference: bool) -> Path:
    text = TEXT.replace("controller:\n  method: tube-rigid\n",
                        f"controller:\n  method: {method}\n  chance: {{state_risk: 0.1}}\n")
    text = text.replace("  x0: [0, 0]\n", f"  x0: [{x0}]\n")
    if not reference:
        head, tail = text.split("reference:\n  r:")
        text = head + "simulation:" + tail.split("simulation:")[1].split("  reference:")[0]
    p = tmp_path / f"{method}_{'ref' if reference else 'reg'}.yaml"
    p.write_text(text)
    return p


def _failed(design: umpc.Design) -> list[str]:
    return [c.name for c in design.checks if not c.ok]


def test_ppi_x0_outside_z_fails_the_tracking_design(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """x₀ = (1.99, 0): inside X, outside Z. The regulation QP takes it (x₀ is not
    constrained), the tracking QP does not: its design fails with the online check, exit 1,
    as the regulation design does at x₀ = (2.05, 0)."""
    reg = umpc.design(_spec(tmp_path, "smpc-ppi", "1.99, 0", reference=False))
    assert reg.ok
    trk = umpc.design(_spec(tmp_path, "smpc-ppi", "1.99, 0", reference=True))
    assert not trk.ok and _failed(trk) == ["online problem feasible at x₀"]
    assert main(["design", str(tmp_path / "smpc-ppi_ref.yaml"), "-o", str(tmp_path / "o"),
                 "-q"]) == 1
    assert "online problem feasible at x₀" in capsys.readouterr().err
    bad = _spec(tmp_path, "smpc-ppi", "2.05, 0", reference=False)
    assert main(["design", str(bad), "-o", str(tmp_path / "o2"), "-q"]) == 1
    assert "z_0 = x_0 ∈ 𝕏_N" in capsys.readouterr().err


@pytest.mark.parametrize("method", ["smpc-ppi", "smpc-prs"])
def test_a_feasible_x0_passes_the_tracking_design(tmp_path: Path, method: str) -> None:
    """At x₀ = 0 the tracking design passes, and its online check is the one that ran."""
    d = umpc.design(_spec(tmp_path, method, "0, 0", reference=True))
    assert d.ok
    assert "online problem feasible at x₀" in [c.name for c in d.checks]


def test_prs_x0_outside_x_fails_the_tracking_design(tmp_path: Path) -> None:
    """smpc-prs with a reference at x₀ = (2.05, 0) ∉ X: refused by the design (exit 1), as
    the regulation design refuses it (x₀ ∉ C_N)."""
    assert not umpc.design(_spec(tmp_path, "smpc-prs", "2.05, 0", reference=False)).ok
    trk = umpc.design(_spec(tmp_path, "smpc-prs", "2.05, 0", reference=True))
    assert not trk.ok and "online problem feasible at x₀" in _failed(trk)
