"""Effective domains ``C_N = {x : the online problem is feasible}`` by support-function LPs.

For an online problem ``G d ≤ h − G_p x`` (every chapter-3 method, see
:class:`~umpc_cli.core.controllers.parametric.ParametricQP`), ``C_N`` is the projection
onto x of the polyhedron ``{(x, d) : G_p x + G d ≤ h}``; ``h(C_N, y)`` is one LP. For
n = 2 the polygon is computed exactly by refining an inner polygon until each edge's
outward normal is a support direction of the edge itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.sets.lp import PolytopeLP
from umpc_cli.errors import SolverError


@dataclass(frozen=True, slots=True)
class Domain:
    """``support`` on ±e_i (any n); for n = 2 also the exact polygon and its area."""

    directions: np.ndarray
    support: np.ndarray
    vertices: np.ndarray | None = None
    area: float | None = None
    lps: int = 0


class _Projection:
    def __init__(self, G_p: np.ndarray, G: np.ndarray, h: np.ndarray) -> None:
        self.n = G_p.shape[1]
        self.lp = PolytopeLP(np.hstack([G_p, G]), h)
        self.count = 0

    def argmax(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        c = np.concatenate([y, np.zeros(self.lp.dim - self.n)])
        r = self.lp.maximize(c)
        self.count += 1
        if not r.ok:
            raise SolverError(f"effective domain: support LP in direction {y} returned "
                              f"{r.status.value} (unbounded domain or empty problem)")
        return r.value, r.x[: self.n]


def _area(V: np.ndarray) -> float:
    x, y = V[:, 0], V[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _ccw(V: np.ndarray) -> np.ndarray:
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def exact_polygon(proj: _Projection, tol: float = 1e-9, max_lps: int = 2000) -> np.ndarray:
    """Vertices (counter-clockwise) of a 2-D projection, exact up to ``tol``."""
    t = 2 * np.pi * np.arange(8) / 8
    pts = [proj.argmax(np.array([np.cos(a), np.sin(a)]))[1] for a in t]
    V = _ccw(np.unique(np.round(np.array(pts), 12), axis=0))
    checked: set[tuple[float, ...]] = set()
    while proj.count < max_lps:
        added = False
        for i in range(len(V)):
            a_pt, b_pt = V[i], V[(i + 1) % len(V)]
            e = b_pt - a_pt
            normal = np.array([e[1], -e[0]])
            norm = np.linalg.norm(normal)
            if norm < 1e-12:
                continue
            normal /= norm
            key = tuple(np.round(np.concatenate([a_pt, b_pt]), 10))
            if key in checked:
                continue
            value, x = proj.argmax(normal)
            if value <= normal @ a_pt + tol * max(1.0, abs(value)):
                checked.add(key)
                continue
            V = _ccw(np.vstack([V, x]))
            added = True
            break
        if not added:
            return V
    raise SolverError(f"effective domain polygon not exact after {max_lps} LPs")


def effective_domain(G_p: np.ndarray, G: np.ndarray, h: np.ndarray, polygon: bool = True
                     ) -> Domain:
    """``C_N`` of ``G d ≤ h − G_p x``: support on ±e_i, and for n = 2 (unless ``polygon``
    is False) the exact polygon."""
    proj = _Projection(G_p, G, h)
    n = proj.n
    E = np.vstack([np.eye(n), -np.eye(n)])
    sup = np.array([proj.argmax(e)[0] for e in E])
    if n != 2 or not polygon:
        return Domain(E, sup, lps=proj.count)
    V = exact_polygon(proj)
    return Domain(E, sup, V, _area(V), proj.count)
