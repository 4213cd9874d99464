"""Check results: x₀ ∈ 𝕏 passes on a margin ≥ 0 (never a tolerance), first_failure, as_dict."""

from __future__ import annotations

import numpy as np
import pytest

from umpc_cli.core.sets.basic import Box
from umpc_cli.core.verification.checks import (
    Check,
    first_failure,
    initial_law_in_constraints,
    initial_state_in_constraints,
)

X = Box([-1.0, -2.0], [1.0, 2.0]).to_hpolytope()


def test_x0_inside_reports_its_margin() -> None:
    c = initial_state_in_constraints(X, [0.5, -1.5])  # margins 0.5, 1.5, 3.5, 0.5 → 0.5
    assert c.ok and c.value == pytest.approx(0.5)
    assert c.name == "x₀ ∈ 𝕏 (state constraints)"
    assert c.field == "simulation.x0" and "margin" in c.detail


def test_x0_on_the_boundary_passes_with_margin_zero() -> None:
    c = initial_state_in_constraints(X, [1.0, 2.0])
    assert c.ok and c.value == 0.0
    assert c.detail == "margin min_i (b_i − a_iᵀx₀) = 0"


def test_x0_outside_by_a_hair_fails_and_names_the_row() -> None:
    """No tolerance in the unsafe direction: 2⁻⁴⁰ ≈ 9.1e-13 outside is outside."""
    c = initial_state_in_constraints(X, [0.0, -2.0 - 2.0**-40])
    assert not c.ok and c.value < 0
    i = next(i for i, (a, b) in enumerate(zip(X.A, X.b, strict=True))
             if a @ [0.0, -2.0 - 2.0**-40] > b)
    assert c.detail == f"row {i} of constraints.state is violated by 9.09495e-13"


def test_first_failure_and_as_dict() -> None:
    a, b, c = Check("a", True), Check("b", False, 1.5, "why"), Check("c", False)
    assert first_failure([a, b, c]) is b
    assert first_failure([a]) is None and first_failure([]) is None
    assert b.as_dict() == {"name": "b", "ok": False, "detail": "why", "value": 1.5}
    assert a.as_dict() == {"name": "a", "ok": True, "detail": ""}  # no value, no key
    assert Check("z", True, 0.0).as_dict()["value"] == 0.0  # a zero value is still reported


def test_law_inside_reports_its_margin() -> None:
    from umpc_cli.core.initial_state import UniformBox

    law = UniformBox([-0.5, -1.0], [0.5, 1.5])  # margins 0.5, 0.5 (x₂ ≤ 2), 0.5, 1.0
    c = initial_law_in_constraints(X, law)
    assert c.ok and c.value == pytest.approx(0.5)
    assert c.field == "simulation.x0" and c.name == "supp x₀ ⊆ 𝕏 (state constraints)"
    assert c.detail.startswith(law.describe() + ": margin")
    touching_law = UniformBox([-1.0, -2.0], [1.0, 2.0])
    touching = initial_law_in_constraints(X, touching_law)
    assert touching.ok and touching.value == 0.0  # the support on the boundary: margin 0
    assert touching.detail.startswith(touching_law.describe() + ": margin")


def test_law_outside_names_the_row_and_a_violating_point() -> None:
    """x₂ up to 2.3 > 2: row 1 (x₂ ≤ 2) violated by 0.3, at a vertex with x₂ = 2.3."""
    from umpc_cli.core.initial_state import PointState, UniformBox

    law = UniformBox([-0.5, 0.0], [0.5, 2.3])
    c = initial_law_in_constraints(X, law)
    assert not c.ok and c.value == pytest.approx(-0.3)
    assert "row 1 of constraints.state is violated by 0.3 on the support" in c.detail
    j = int(c.detail.split("e.g. at vertex ")[1].split(" ")[0])
    assert law.extreme_points()[j][1] == 2.3
    p = initial_law_in_constraints(X, PointState(np.array([0.0, -2.5])))
    assert not p.ok and p.value == pytest.approx(-0.5) and "row 3 " in p.detail
    assert "e.g. at x₀ [" in p.detail and "-2.5]" in p.detail
