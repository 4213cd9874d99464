"""The normalized problem the core works on: ``x⁺ = Ax + Bu + w`` with constraints.

Built by the spec layer (``umpc_cli.spec.to_problem``) from a validated spec; the core
never sees YAML. Constraint rows are kept in the three groups the user wrote (state,
input, mixed) and also offered as the thesis's normalized stage set (3.3)
``Y = {(x, u) : c_iᵀx + d_iᵀu ≤ 1}``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from umpc_cli.core.distributions import Distribution
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances


@dataclass(frozen=True, eq=False)
class StageConstraints:
    """``Y = {(x, u) : C x + D u ≤ 1}`` (3.3), rows labelled ``state[i]``, ``input[i]``,
    ``mixed[i]`` after the spec entries they came from."""

    C: np.ndarray
    D: np.ndarray
    labels: tuple[str, ...]

    @property
    def n_rows(self) -> int:
        return self.C.shape[0]

    def eta(self, K: np.ndarray) -> np.ndarray:
        """``η_i = c_i + Kᵀd_i`` as rows: the constraint on x when ``u = Kx``."""
        return self.C + self.D @ K


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything a method needs, as arrays and sets; immutable.

    ``P``, ``K``, ``K_f`` are ``None`` where the spec says ``lqr``. ``options`` holds the
    validated method options (plain values). Simulation defaults live here too.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    X: HPolytope | None
    U: HPolytope | None
    mixed: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    W: ConvexSet | None
    distribution: Distribution | None
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray | None = None
    K: np.ndarray | None = None
    K_f: np.ndarray | None = None
    x_ref: np.ndarray | None = None
    N: int = 10
    method: str = "tube-tvcs"
    options: Mapping[str, Any] = field(default_factory=dict)
    x0: np.ndarray | None = None
    steps: int = 20
    runs: int = 100
    seed: int = 0
    tolerances: Tolerances = DEFAULT_TOLERANCES
    spec_sha256: str = ""

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    def stage_constraints(self) -> StageConstraints:
        """All constraints as normalized rows ``c_iᵀx + d_iᵀu ≤ 1`` (3.3).

        Rows with ``b_i = +∞`` are dropped; ``b_i ≤ 0`` cannot be normalized (the origin
        would not be in the interior of Y) and is rejected by the spec layer first.
        """
        n, m = self.n, self.m
        Cs, Ds, labels = [], [], []

        def add(C: np.ndarray, D: np.ndarray, b: np.ndarray, group: str) -> None:
            for i in range(b.size):
                if np.isfinite(b[i]):
                    Cs.append(C[i] / b[i])
                    Ds.append(D[i] / b[i])
                    labels.append(f"{group}[{i}]")

        if self.X is not None:
            add(self.X.A, np.zeros((self.X.n_facets, m)), self.X.b, "state")
        if self.U is not None:
            add(np.zeros((self.U.n_facets, n)), self.U.A, self.U.b, "input")
        if self.mixed is not None:
            add(*self.mixed, "mixed")
        return StageConstraints(
            np.array(Cs).reshape(-1, n), np.array(Ds).reshape(-1, m), tuple(labels)
        )

    def with_method(self, method: str, options: Mapping[str, Any] | None = None) -> Problem:
        """The same problem under another method (``--method``)."""
        from dataclasses import replace

        return replace(self, method=method, options=dict(options or self.options))
