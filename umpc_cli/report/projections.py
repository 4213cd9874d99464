"""Sets of n ≥ 3 states in the plane: projections onto pairs of state coordinates.

The projection of a polytope {x : A x ≤ b} onto coordinates (i, j) is drawn as the polygon
{y : d_kᵀ y ≤ h(d_k)} over ``DIRECTIONS`` unit directions d_k of the (x_i, x_j) plane,
h the support function (one LP per direction): every edge touches the true projection, so
the drawn polygon contains it and differs from it by less than the spacing of the
directions allows. Cross-sections ⊕ A_Kʲ𝒲 (3.11) project exactly: the projection of a
Minkowski sum is the sum of the projections.
"""

from __future__ import annotations

from typing import Any

import numpy as np

DIRECTIONS = 64
MAX_PAIRS = 3


def pairs(n: int) -> list[tuple[int, int]]:
    """The coordinate pairs drawn: all three for n = 3, else (1,2), (3,4), ... (at most 3)."""
    if n == 3:
        return [(0, 1), (0, 2), (1, 2)]
    return [(i, i + 1) for i in range(0, n - 1, 2)][:MAX_PAIRS]


def project(A: np.ndarray, b: np.ndarray, i: int, j: int, box: float | None = None
            ) -> tuple[np.ndarray, np.ndarray] | None:
    """Rows ``(D, h)`` of the outer polygon of the projection of {x : A x ≤ b} onto
    (x_i, x_j); unbounded directions are cut at ``box`` (``None``: drop them)."""
    from umpc_cli.core.sets.polytope import HPolytope
    from umpc_cli.errors import UmpcError

    n = A.shape[1]
    th = 2 * np.pi * np.arange(DIRECTIONS) / DIRECTIONS
    D2 = np.column_stack([np.cos(th), np.sin(th)])
    Y = np.zeros((DIRECTIONS, n))
    Y[:, i], Y[:, j] = D2[:, 0], D2[:, 1]
    try:
        h = np.asarray(HPolytope(A, b).support(Y), float)
    except (UmpcError, ValueError, RuntimeError):
        return None
    ok = np.isfinite(h)
    if box is not None:
        h = np.where(ok, h, box)
        ok = np.ones_like(ok)
    if ok.sum() < 3:
        return None
    return D2[ok], h[ok]


def projected_sections(design: dict[str, Any], N: int, i: int, j: int
                       ) -> list[np.ndarray] | None:
    """Vertices of the projections onto (x_i, x_j) of ``S̃_k = ⊕_{l<k} A_Kˡ𝒲`` (3.11),
    k = 0..N, from design.json's system, K and polytopic 𝒲; ``None`` where it lacks them
    or 𝒲 has no interior (then its vertices are not enumerated)."""
    from scipy.spatial import ConvexHull, QhullError

    from umpc_cli.core.sets.polytope import HPolytope
    from umpc_cli.errors import UmpcError

    W, sysm = design.get("disturbance_set"), design.get("system")
    if W is None or sysm is None or not design.get("K"):
        return None
    A_K = np.asarray(sysm["A"], float) + np.asarray(sysm["B"], float) @ np.asarray(design["K"])
    n = A_K.shape[0]
    if n > 12:  # 2^n vertices of a box 𝒲: too many to enumerate for a picture
        return None
    try:
        V_W = HPolytope(np.asarray(W["A"], float), np.asarray(W["b"], float)).vertices()
    except (UmpcError, ValueError, RuntimeError, QhullError):
        return None
    P = np.zeros((2, n))
    P[0, i], P[1, j] = 1.0, 1.0
    out, V, M = [np.zeros((1, 2))], np.zeros((1, 2)), np.eye(n)
    for _ in range(N):
        V = (V[:, None, :] + (V_W @ (P @ M).T)[None, :, :]).reshape(-1, 2)
        try:
            V = V[ConvexHull(V).vertices]
        except QhullError:
            return None
        out.append(V)
        M = M @ A_K
    return out
