"""The iteration certificate: the partition along DAQP's iterations gives the exact worst
case of the reference method (:func:`dual_active_set`) on a small condensed MPC QP."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from umpc_cli.core.solvers.ldp import dense_ldp
from umpc_cli.core.verification.iterations import (
    certify_iterations,
    dual_active_set,
    feasible_parameters,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "solvers"))
from mpqp_cases import mpc_qp  # noqa: E402


def test_exact_certificate_is_the_worst_count_on_a_dense_grid() -> None:
    H, F, G, h, G_p, lo, hi = mpc_qp(2, 1, 3, seed=21)
    qp = SimpleNamespace(H=H, F=F, f=np.zeros(H.shape[0]), G=G, g=h, E=-G_p)
    ldp = dense_ldp(qp)
    samples = feasible_parameters(G, h, -G_p, 300, np.random.default_rng(0))
    cert = certify_iterations(ldp, np.arange(2), G, h, -G_p, samples, max_seconds=120)
    assert cert.method == "exact" and cert.reason is None and cert.leaves > 10
    a, b = np.meshgrid(np.linspace(lo[0], hi[0], 70), np.linspace(lo[1], hi[1], 70))
    counts = []
    for theta in np.column_stack([a.ravel(), b.ravel()]):
        status, k, _ = dual_active_set(ldp, ldp.rhs(theta))
        if status == "optimal":
            counts.append(k)
    assert len(counts) > 500
    assert max(counts) == cert.worst_case == cert.limit  # attained, never exceeded
    assert cert.as_dict()["worst_case_iterations"] == cert.worst_case


def test_budget_spent_is_not_a_certificate() -> None:
    H, F, G, h, G_p, _, _ = mpc_qp(2, 1, 3, seed=21)
    qp = SimpleNamespace(H=H, F=F, f=np.zeros(H.shape[0]), G=G, g=h, E=-G_p)
    ldp = dense_ldp(qp)
    samples = feasible_parameters(G, h, -G_p, 300, np.random.default_rng(0))
    cert = certify_iterations(ldp, np.arange(2), G, h, -G_p, samples, max_nodes=3)
    assert cert.method == "empirical" and cert.worst_case is None
    assert "budget" in cert.reason and cert.limit == 2 * cert.empirical_max
    assert "not a certificate" in cert.as_dict()["description"]


def _removal_qp() -> tuple[np.ndarray, ...]:
    """A random 3-variable QP in a 2-D parameter (|θ_i| ≤ h as zero rows of G) on which
    DAQP's cold path removes a constraint, and the worst case needs that removal."""
    rng = np.random.default_rng(9)
    Mh = rng.normal(size=(3, 3))
    H = Mh @ Mh.T + 0.5 * np.eye(3)
    F = 2 * rng.normal(size=(3, 2))
    G = rng.normal(size=(7, 3))
    h = rng.uniform(0.5, 1.5, 7)
    G_p = np.vstack([0.5 * rng.normal(size=(3, 2)), [[1, 0], [-1, 0], [0, 1], [0, -1.0]]])
    G[-4:] = 0.0
    return H, F, G, h, G_p


def test_exact_certificate_counts_the_removal_steps() -> None:
    """The removal branch of the partition (λ* with a negative component: a constraint
    leaves the working set, one iteration) against the reference method on a dense grid
    of the feasible parameters: paths with a removal (more iterations than additions + 1)
    reach 5, paths without only 4, and the certificate is exactly 5."""
    H, F, G, h, G_p = _removal_qp()
    qp = SimpleNamespace(H=H, F=F, f=np.zeros(3), G=G, g=h, E=-G_p)
    ldp = dense_ldp(qp)
    samples = feasible_parameters(G, h, -G_p, 100, np.random.default_rng(0))
    cert = certify_iterations(ldp, np.arange(2), G, h, -G_p, samples, max_seconds=120)
    assert cert.method == "exact" and cert.relaxed_ratio_tests == 0 and cert.singular_steps == 0
    a, b = np.meshgrid(np.linspace(-1.5, 1.5, 90), np.linspace(-1.5, 1.5, 90))
    with_removal, without = [], []
    for theta in np.column_stack([a.ravel(), b.ravel()]):
        if not ldp.parameter_ok(theta, tol=0.0):
            continue
        status, k, W = dual_active_set(ldp, ldp.rhs(theta))
        if status == "optimal":
            (with_removal if k > len(W) + 1 else without).append(k)
    assert len(with_removal) >= 10 and len(without) > 2000
    assert max(without) == 4 and max(with_removal) == 5 == cert.worst_case
