"""Check results: x₀ ∈ 𝕏 passes on a margin ≥ 0 (never a tolerance), first_failure, as_dict."""

from __future__ import annotations

import pytest

from umpc_cli.core.sets.basic import Box
from umpc_cli.core.verification.checks import Check, first_failure, initial_state_in_constraints

X = Box([-1.0, -2.0], [1.0, 2.0]).to_hpolytope()


def test_x0_inside_reports_its_margin() -> None:
    c = initial_state_in_constraints(X, [0.5, -1.5])  # margins 0.5, 1.5, 3.5, 0.5 → 0.5
    assert c.ok and c.value == pytest.approx(0.5)
    assert c.field == "simulation.x0" and "margin" in c.detail


def test_x0_on_the_boundary_passes_with_margin_zero() -> None:
    c = initial_state_in_constraints(X, [1.0, 2.0])
    assert c.ok and c.value == 0.0


def test_x0_outside_by_a_hair_fails_and_names_the_row() -> None:
    """No tolerance in the unsafe direction: 1e-12 outside is outside."""
    c = initial_state_in_constraints(X, [0.0, -2.0 - 1e-12])
    assert not c.ok and c.value < 0
    i = next(i for i, (a, b) in enumerate(zip(X.A, X.b, strict=True))
             if a @ [0.0, -2.0 - 1e-12] > b)
    assert f"row {i} " in c.detail and "violated" in c.detail


def test_first_failure_and_as_dict() -> None:
    a, b, c = Check("a", True), Check("b", False, 1.5, "why"), Check("c", False)
    assert first_failure([a, b, c]) is b
    assert first_failure([a]) is None and first_failure([]) is None
    assert b.as_dict() == {"name": "b", "ok": False, "detail": "why", "value": 1.5}
    assert a.as_dict() == {"name": "a", "ok": True, "detail": ""}  # no value, no key
    assert Check("z", True, 0.0).as_dict()["value"] == 0.0  # a zero value is still reported
