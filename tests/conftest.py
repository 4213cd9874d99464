"""Shared test configuration: hypothesis profiles and a fixed terminal width.

Profiles: ``ci`` (default) is derandomized with no deadline, so every run explores the
same examples and timing noise on a loaded machine never fails a test; ``dev`` explores
new random examples (``HYPOTHESIS_PROFILE=dev pytest``).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True)
def terminal_width(monkeypatch: pytest.MonkeyPatch) -> int:
    """Pin rich's terminal width (it reads ``COLUMNS`` when a Console is built)."""
    monkeypatch.setenv("COLUMNS", "120")
    return 120


@pytest.fixture
def lp_count(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """``lp_count[0]``: the LPs (``PolytopeLP.maximize`` calls) made since the test began
    (reset it by assigning 0)."""
    from umpc_cli.core.sets.lp import PolytopeLP

    count = [0]
    original = PolytopeLP.maximize

    def counted(self, y):  # noqa: ANN001, ANN202
        count[0] += 1
        return original(self, y)

    monkeypatch.setattr(PolytopeLP, "maximize", counted)
    return count
