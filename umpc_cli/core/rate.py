"""Input-rate limits and penalties by state augmentation, once for every method.

With ``constraints.input_rate`` (a set Δ on ``Δu_k = u_k − u_{k−1}``) or ``cost.R_delta``
the problem every method designs is that of ``ξ_k = (x_k, u_{k−1})`` driven by
``v_k = Δu_k``::

    ξ⁺ = [A B; 0 I] ξ + [B; I] v + [E; 0] d,      u_k = u_{k−1} + v_k,

with the state set ``X × U`` (``u_k ∈ U`` is the u-block of ξ_{k+1}, and ``u_{−1} ∈ U`` is
checked by the spec layer), the input set Δ, mixed and output rows ``C x + D u ≤ b``
written ``[C D] ξ + D v ≤ b``, and the stage cost ``xᵀQx + u_{k−1}ᵀR u_{k−1} + vᵀR_Δ v``
(weights ``Q_ξ = diag(Q, R)``, ``R_ξ = R_Δ``): over an infinite horizon it is the cost
``Σ xᵀQx + uᵀRu + ΔuᵀR_Δ Δu`` shifted by the constant ``u_{−1}ᵀR u_{−1}``. The disturbance
acts on the x-block only, so ``W_ξ = E_ξ D`` is flat (never full-dimensional): every set
built on it is the same support-function computation as for ``disturbance.input``.

Each method, each invariant set and each certificate then sees the augmented problem;
:class:`~umpc_cli.core.controllers.rate.RateController` keeps ``u_{k−1}`` as the
controller's memory so that the closed loop, the API and simulation.json stay in terms
of x and u.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from umpc_cli.core.distributions import LinearMap
from umpc_cli.core.problem import Outputs, Problem, RateLift  # noqa: F401 - re-exported
from umpc_cli.core.sets.basic import LinearImage
from umpc_cli.core.sets.polytope import HPolytope


def _pad(P: HPolytope | None, left: int, right: int) -> HPolytope | None:
    if P is None:
        return None
    r = P.A.shape[0]
    return HPolytope(np.hstack([np.zeros((r, left)), P.A, np.zeros((r, right))]), P.b)


def augment(base: Problem, Delta: HPolytope | None, R_delta: np.ndarray,
            u_prev: np.ndarray) -> Problem:
    """The problem of ``ξ = (x, u_{k−1})`` with input ``Δu`` (module docstring)."""
    n, m = base.n, base.m
    A = np.block([[base.A, base.B], [np.zeros((m, n)), np.eye(m)]])
    B = np.vstack([base.B, np.eye(m)])
    parts = [S for S in (_pad(base.X, 0, m), _pad(base.U, n, 0)) if S is not None]
    X = (HPolytope(np.vstack([S.A for S in parts]), np.concatenate([S.b for S in parts]))
         if parts else None)
    mixed = None
    if base.mixed is not None:
        C, D, b = base.mixed
        mixed = (np.hstack([C, D]), D, b)
    outputs = None
    if base.outputs is not None or base.Y_out is not None:
        o = base.output_map
        outputs = Outputs(np.hstack([o.C, o.D]), o.D, o.names, o.units)
    E0 = base.E if base.E is not None else np.eye(n)
    E = np.vstack([E0, np.zeros((m, E0.shape[1]))])
    W = None if base.d_set is None else LinearImage(E, base.d_set)
    dist = None if base.d_distribution is None else LinearMap(E, base.d_distribution)
    names = dict(base.names)
    names["states"] = (*base.state_names, *(f"{u} (k−1)" for u in base.input_names))
    names["inputs"] = tuple(f"Δ{u}" for u in base.input_names)
    units = {"states": (*base.state_units, *base.input_units), "inputs": base.input_units}
    return replace(
        base, A=A, B=B, X=X, U=Delta, mixed=mixed, outputs=outputs, W=W, distribution=dist,
        E=E, E_form=(base.E_form + "; " if base.E_form else "")
        + "rate augmentation ξ = (x, u_{k−1}): W × {0}",
        Q=np.block([[base.Q, np.zeros((n, m))], [np.zeros((m, n)), base.R]]), R=R_delta,
        x0=None if base.x0 is None else np.concatenate([base.x0, u_prev]),
        names=names, units=units, rate=RateLift(base, Delta, R_delta, u_prev))
