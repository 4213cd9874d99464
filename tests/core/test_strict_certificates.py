"""Every ✓ passes on a margin ≥ 0, never on a tolerance in the unsafe direction."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.sets.invariant import RPICertificate, certify_rpi
from umpc_cli.core.synthesis import tube
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

THESIS = Path(__file__).resolve().parents[2] / "configs" / "thesis"


@pytest.mark.parametrize("config", ["ch3_ex1_double_integrator", "ch3_ex2_ac9"])
def test_x_f_is_strictly_rpi(config: str) -> None:
    """The claimed X_f passes a fresh certificate with every facet margin ≥ 0 (AC9 needs
    max_rpi's δ-tightened rerun: its plain iteration leaves a margin of −4.5e-13)."""
    d = design_function("tube-tvcs")(load_problem(THESIS / f"{config}.yaml"))
    A_K = d.problem.A + d.problem.B @ d.K
    cert = certify_rpi(A_K, d.sets["X_f"], d.problem.W)
    assert cert.worst >= 0.0
    assert d.sets_info["X_f"]["certified_margin"] >= 0.0


@pytest.mark.parametrize("defect", [-1e-12, -1e-4])
def test_x_f_check_fails_on_any_negative_margin(defect: float,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    real = tube.max_rpi

    def worse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        res = real(*args, **kwargs)
        return replace(res, certificate=RPICertificate(
            np.minimum(res.certificate.margins, defect)))

    monkeypatch.setattr(tube, "max_rpi", worse)
    with pytest.raises(AssumptionError, match="X_f robustly positively invariant"):
        design_function("tube-tvcs")(load_problem(THESIS / "ch3_ex1_double_integrator.yaml"))
