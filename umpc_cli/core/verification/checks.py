"""Small pure check results: every assumption a method relies on is computed and reported."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Check:
    """One checked assumption: ``ok``, the number behind it, and a human-readable detail.

    ``field`` names the spec field the assumption is about (for error messages).
    """

    name: str
    ok: bool
    value: float | None = None
    detail: str = ""
    field: str | None = None

    def as_dict(self) -> dict:
        d = {"name": self.name, "ok": bool(self.ok), "detail": self.detail}
        if self.value is not None:
            d["value"] = float(self.value)
        return d


def first_failure(checks: list[Check]) -> Check | None:
    """The first failed check, if any."""
    return next((c for c in checks if not c.ok), None)
