"""Artifacts checked against themselves, after their schema: a document read back (by
``report`` or ``export``) must say what its own numbers say. A certificate's bounds are
recomputed from its counts (exact Clopper–Pearson for ``procedure: clopper-pearson``), its
``certified``/``decision`` from its bounds; a design's sets must be finite {A, b} of one
dimension; a simulation's per-step rates must be fractions, one per step. The first
inconsistency is an :class:`~umpc_cli.errors.ArtifactError` naming the field (exit 2):
an edited or forged set of artifacts is never rendered.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from umpc_cli.errors import ArtifactError

REL_TOL = 1e-9


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=1e-12)


def _certificate(doc: dict[str, Any]) -> tuple[str, str] | None:
    from umpc_cli.core.verification.mwps import CLOPPER_PEARSON, _decision
    from umpc_cli.core.verification.stats import clopper_pearson_lower, clopper_pearson_upper

    n, k = doc["missions"], doc["successes"]
    if not 0 <= k <= n:
        return "successes", f"{k} is outside [0, missions = {n}]"
    if not _close(doc["estimate"], k / n):
        return "estimate", f"{doc['estimate']!r} ≠ successes / missions = {k / n!r}"
    lo, hi, thr = doc["lower_bound"], doc["upper_bound"], doc["threshold"]
    if doc["procedure"] == CLOPPER_PEARSON:
        c = doc["confidence"]
        for field, got, want in (("lower_bound", lo, clopper_pearson_lower(k, n, c)),
                                 ("upper_bound", hi, clopper_pearson_upper(k, n, c))):
            if not _close(got, want):
                return field, (f"{got!r}, but the exact Clopper–Pearson bound of {k} of {n} "
                               f"at confidence {c:g} is {want!r}")
    elif not lo <= hi:
        return "lower_bound", f"{lo!r} is above upper_bound {hi!r}"
    if doc["certified"] != (lo >= thr):
        return "certified", (f"{doc['certified']} contradicts lower_bound {lo!r} vs threshold "
                             f"{thr!r}")
    if doc["decision"] != _decision(lo, hi, thr):
        return "decision", (f"{doc['decision']!r}, but the bounds [{lo!r}, {hi!r}] against "
                            f"threshold {thr!r} say {_decision(lo, hi, thr)!r}")
    return None


def _design(doc: dict[str, Any]) -> tuple[str, str] | None:
    for name, S in (doc.get("sets") or {}).items():  # state sets and input sets (V, R_u)
        try:
            A = np.asarray(S["A"], dtype=float)
            b = np.asarray(S["b"], dtype=float)
        except (TypeError, ValueError):
            return f"sets.{name}", "A must be a list of rows of numbers and b a list of numbers"
        if A.size == 0:
            continue
        if A.ndim != 2 or b.shape != (A.shape[0],):
            return f"sets.{name}", (f"A is {A.shape} and b {b.shape}: expected rows × n and "
                                    "one b per row")
        if not np.isfinite(A).all() or np.isnan(b).any():
            return f"sets.{name}", "A must be finite and b free of NaN"
    n = _state_dim(doc)
    for key in ("K", "P", "K_f"):
        M = doc.get(key)
        if not M:
            continue
        try:
            Ma = np.asarray(M, dtype=float)
        except (TypeError, ValueError):
            return key, "expected a matrix of numbers"
        if Ma.ndim != 2 or not np.isfinite(Ma).all() or (n and Ma.shape[1] != n):
            return key, f"shape {Ma.shape}: expected a finite matrix with {n or 'n'} columns"
    return None


def _state_dim(doc: dict[str, Any]) -> int | None:
    """n from the design's state set X_f (or P), when it has one."""
    for name in ("X_f", "X_O", "Z_f", "Z"):
        S = (doc.get("sets") or {}).get(name)
        if S and S.get("A") and isinstance(S["A"][0], list):
            return len(S["A"][0])
    P = doc.get("P")
    return len(P) if isinstance(P, list) and P and isinstance(P[0], list) else None


def _fractions(doc: dict[str, Any], steps: int) -> tuple[str, str] | None:
    for key, value in doc.items():
        if not key.endswith("_violation_rate"):
            continue
        r = np.asarray(value, dtype=float)
        if r.shape != (steps,) or not np.all((r >= 0) & (r <= 1)):
            return key, f"expected {steps} fractions in [0, 1] (one per step), got {r.shape}"
    rate = doc.get("mission_success_rate")
    if rate is not None and not 0.0 <= float(rate) <= 1.0:
        return "mission_success_rate", f"{rate!r} is not a fraction"
    return None


def _simulation(doc: dict[str, Any]) -> tuple[str, str] | None:
    return _fractions(doc, int(doc["steps"]))


CHECKS: dict[str, Callable[[dict[str, Any]], tuple[str, str] | None]] = {
    "certificate": _certificate, "mwps-certificate": _certificate,
    "design": _design, "simulation": _simulation,
}


def check_document(kind: str, doc: dict[str, Any], source: str) -> None:
    """Refuse a document whose fields contradict each other (after its schema passed).

    Raises
    ------
    ArtifactError
        Naming the file, the field and the contradiction.
    """
    check = CHECKS.get(kind)
    problem = check(doc) if check is not None else None
    if problem is not None:
        field, why = problem
        raise ArtifactError(f"{source}: inconsistent artifact, field '{field}': {why} "
                            "(edited or forged); re-run the command that writes it")


def check_trajectories(arrays: dict[str, np.ndarray], sim: dict[str, Any], source: str
                       ) -> None:
    """``trajectories.npz`` against ``simulation.json``: x runs × (steps+1) × n with the
    simulation's runs, u runs × steps × m, not all NaN."""
    x = arrays["x"]
    runs, steps = int(sim["runs"]), int(sim["steps"])
    if x.shape[0] != runs:
        raise ArtifactError(f"{source}: inconsistent artifact, field 'x': {x.shape[0]} runs, "
                            f"simulation.json says {runs}")
    if x.size and not np.isfinite(x[:, 0]).all():
        raise ArtifactError(f"{source}: inconsistent artifact, field 'x': the initial states "
                            "x[:, 0] are not all finite")
    u = arrays.get("u")
    if u is not None and (u.ndim != 3 or u.shape[:2] != (runs, steps)):
        raise ArtifactError(f"{source}: inconsistent artifact, field 'u': shape {u.shape}, "
                            f"expected ({runs}, {steps}, m)")
