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


def initial_state_in_constraints(X, x0) -> Check:  # noqa: ANN001 - HPolytope, array
    """``x₀ ∈ 𝕏``: the spec's initial state satisfies the state constraints. The value is
    the margin ``min_i (b_i − a_iᵀx₀)``; it passes on a margin ≥ 0, never a tolerance."""
    import numpy as np

    x0 = np.asarray(x0, dtype=float)
    slack = X.b - X.A @ x0
    i = int(np.argmin(slack))
    margin = float(slack[i])
    detail = (f"margin min_i (b_i − a_iᵀx₀) = {margin:.6g}" if margin >= 0 else
              f"row {i} of constraints.state is violated by {-margin:.6g}")
    return Check("x₀ ∈ 𝕏 (state constraints)", margin >= 0.0, margin, detail, "simulation.x0")


def initial_law_in_constraints(X, law) -> Check:  # noqa: ANN001 - HPolytope, InitialState
    """``supp D ⊆ 𝕏`` for a law D of x₀: the value is the margin ``min_i (b_i − h(supp D,
    a_i))`` with the support h computed exactly (box), by LP (polytope) or over every row
    (samples); it passes on a margin ≥ 0, never a tolerance."""
    import numpy as np

    slack = X.b - law.support(X.A)
    i = int(np.argmin(slack))
    margin = float(slack[i])
    if margin >= 0:
        detail = (f"{law.describe()}: margin min_i (b_i − h(supp, a_i)) = {margin:.6g} "
                  "(every initial state satisfies the state constraints)")
    else:
        pts = law.extreme_points()
        j = int(np.argmax(pts @ X.A[i]))
        detail = (f"{law.describe()}: row {i} of constraints.state is violated by "
                  f"{-margin:.6g} on the support, e.g. at {law.point_label(j)} "
                  f"[{', '.join(f'{float(v):.6g}' for v in pts[j])}]")
    return Check("supp x₀ ⊆ 𝕏 (state constraints)", margin >= 0.0, margin, detail,
                 "simulation.x0")
