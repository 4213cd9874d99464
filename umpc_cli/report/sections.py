"""The sections of a report: tables and figures built from a :class:`Bundle`."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from umpc_cli.report import schemas
from umpc_cli.report.bundle import MAX_DRAWN_RUNS, Bundle, Cell, Section, Table, dt_of
from umpc_cli.report.overview import overview, x0_phrase

# --- formatting --------------------------------------------------------------------------


def _fmt(v: Any) -> str:  # noqa: ANN401
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dict | list):  # data as compact JSON, not a Python repr
        return json.dumps(v, ensure_ascii=False, separators=(", ", ": "))
    return str(v)


def _mat(M: Any) -> Cell:  # noqa: ANN401
    return Cell(np.array2string(np.asarray(M, dtype=float), precision=4, suppress_small=True,
                                max_line_width=110), "mono")


def _ok(ok: bool) -> Cell:
    return Cell("✓ pass" if ok else "✗ fail", "pass" if ok else "fail")


def _value_cell(v: Any) -> Cell:  # noqa: ANN401
    """Numbers do not wrap (``num``); text and data do, so a long value never widens the
    page past the window."""
    text = _fmt(v)
    return Cell(text, "num" if v is None or isinstance(v, int | float) or len(text) <= 40
                else "")


def _kv(caption: str, rows: list[tuple[str, Any]], collapsed: bool = False) -> Table:
    return Table(caption, ["quantity", "value"],
                 [[Cell(k), v if isinstance(v, Cell) else _value_cell(v)] for k, v in rows],
                 collapsed)


def _label(name: str, unit: str, symbol: str, i: int) -> str:
    """``p [m]``; a default name ``x3`` reads as the mathtext ``$x_3$``."""
    from umpc_cli.report.figures import plain

    text = rf"${symbol}_{{{i + 1}}}$" if name in ("", f"{symbol}{i + 1}") else plain(name)
    return f"{text} [{plain(unit)}]" if unit else text


def labels(b: Bundle, kind: str) -> list[str]:
    """Axis labels of the states (``kind="states"``) or inputs, with units, from the
    ``names``/``units`` design.json or simulation.json carries (else x₁…, u₁…)."""
    symbol = {"states": "x", "inputs": "u", "outputs": "y"}[kind]
    doc = next((d for d in (b.design, b.simulation) if d and d.get("names")), None)
    if doc is not None:
        names = list(doc["names"].get(kind) or [])
        units = list((doc.get("units") or {}).get(kind) or [""] * len(names))
        return [_label(nm, un, symbol, i) for i, (nm, un) in enumerate(zip(
            names, units + [""] * (len(names) - len(units)), strict=False))]
    d = b.n if kind == "states" else (b.trajectories["u"].shape[2] if b.trajectories is not None
                                      and "u" in b.trajectories else 0)
    return [_label("", "", symbol, i) for i in range(d or 0)]


def _pair(b: Bundle, i: int = 0, j: int = 1) -> tuple[str, str] | None:
    lab = labels(b, "states")
    return (lab[i], lab[j]) if len(lab) > max(i, j) else None


# --- plane geometry (n = 2) ------------------------------------------------------------


@dataclass
class Plane:
    """The 2-D sets of a design: design sets, the constraint set 𝒳 and tightened 𝒳_k."""

    sets: dict[str, tuple[np.ndarray, np.ndarray]]
    X: tuple[np.ndarray, np.ndarray] | None
    layers: list[tuple[int, np.ndarray, np.ndarray]]
    notes: list[str]


def _constraint_rows(design: dict[str, Any]) -> Any:  # noqa: ANN401
    """The normalized rows in x and u: design.json ``constraints``, or with a rate
    augmentation (rows in ξ = (x, u_{k−1}) and Δu) those of the plant, ``rate.constraints``."""
    rate = design.get("rate")
    return rate.get("constraints") if isinstance(rate, dict) else design.get("constraints")


def _plane(design: dict[str, Any] | None) -> Plane:
    """Reconstruct 𝒳 and 𝒳_k = {x : c_iᵀx ≤ 1 − f_(k,i)} (3.18) where the artifact allows."""
    if design is None:
        return Plane({}, None, [], [])
    sets = {k: (np.asarray(S["A"], float), np.asarray(S["b"], float))
            for k, S in design["sets"].items() if S["A"] and len(S["A"][0]) == 2}
    notes: list[str] = []
    X, layers = None, []
    rows, tight = _constraint_rows(design), design["tightening"]
    if isinstance(rows, dict) and "C" in rows:
        C = np.asarray(rows["C"], float).reshape(-1, 2)
        D = np.asarray(rows.get("D") or np.zeros((C.shape[0], 0)), float).reshape(C.shape[0], -1)
        state = np.all(D == 0, axis=1) & np.any(C != 0, axis=1)
        if state.any():
            X = (C[state], np.ones(int(state.sum())))
        f = np.asarray(tight.get("f", []), float)
        if X is not None and f.ndim == 2 and f.shape[1] == C.shape[0]:
            layers = [(k, C[state], 1.0 - f[k, state]) for k in range(f.shape[0])]
        elif X is not None:
            notes.append("tightened sets: this method's tightening table has no per-row "
                         "stage constants f_(k,i); they are not drawn")
    elif "Z" in sets and np.size(tight.get("h_x", [])) == sets["Z"][1].size:
        A_Z, b_Z = sets["Z"]
        X = (A_Z, b_Z + np.asarray(tight["h_x"], float))
        notes.append("𝒳 is reconstructed from 𝒵 and h_x = b_𝒳 − b_𝒵 (4.26).")
    else:
        notes.append("The constraint set 𝒳 and the tightened sets 𝒳_k are not drawn: "
                     "design.json carries no constraint rows (field constraints: {C, D}).")
    return Plane(sets, X, layers, notes)


def _bounded_vertices(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    from umpc_cli.report.figures import polygon

    big = 1e6 * max(1.0, float(np.abs(b).max(initial=1.0)))
    V = polygon(A, b, (np.full(2, -big), np.full(2, big)))
    if V is None or np.abs(V).max() >= 0.999 * big:
        return None
    return V


def _with_error_set(plane: Plane, secs: list[np.ndarray]) -> list[np.ndarray] | None:
    """Output feedback: each cross-section ⊕ E (vertex sums, hull), the tube of the true
    state; ``None`` without an error set E."""
    if "E" not in plane.sets:
        return None
    from scipy.spatial import ConvexHull

    VE = _bounded_vertices(*plane.sets["E"])
    if VE is None:
        return None
    out = []
    for V in secs:
        P = (V[:, None, :] + VE[None, :, :]).reshape(-1, 2)
        H = P[ConvexHull(P).vertices]
        out.append(H)
    return out


def _box(plane: Plane, points: list[np.ndarray]):  # noqa: ANN202
    """Plot box: the design sets and points, stretched to the edges of 𝒳 within reach."""
    from umpc_cli.report.figures import bounding_box, polygon

    pts = list(points)
    for A, b in plane.sets.values():
        V = _bounded_vertices(A, b)
        if V is not None:
            pts.append(V)
    if plane.X is not None and not pts:
        V = _bounded_vertices(*plane.X)
        if V is not None:
            pts.append(V)
    if not pts:
        return None
    lo, hi = bounding_box(pts, pad=0.0)
    if plane.X is not None:
        span = hi - lo
        V = polygon(*plane.X, (lo - 3 * span, hi + 3 * span))
        if V is not None:
            vlo, vhi = V.min(axis=0), V.max(axis=0)
            lo = np.where(vlo >= lo - 1.5 * span, np.minimum(lo, vlo), lo)
            hi = np.where(vhi <= hi + 1.5 * span, np.maximum(hi, vhi), hi)
    return bounding_box([lo, hi])


def _regions(plane: Plane, box, with_X: bool = True) -> list:  # noqa: ANN001
    from umpc_cli.report.figures import Region, polygon, set_label

    out = []
    if with_X and plane.X is not None:
        V = polygon(*plane.X, box)
        if V is not None:
            out.append(Region("X", V, set_label("X"), filled=False))
    for name, (A, b) in plane.sets.items():
        V = polygon(A, b, box)
        if V is not None:
            out.append(Region(name, V, set_label(name), dashed=name in ("R_u", "Z")))
    return out


# --- sections --------------------------------------------------------------------------


def _subsample(a: np.ndarray, limit: int = MAX_DRAWN_RUNS) -> np.ndarray:
    return a[np.linspace(0, a.shape[0] - 1, min(limit, a.shape[0])).round().astype(int)]


def _summary(b: Bundle) -> Section:
    s = Section("summary", "Problem and settings")
    head = next(d for d in (b.design, b.simulation, b.comparison, b.certificate) if d)
    rows: list[tuple[str, Any]] = [("spec name", head["spec_name"]), ("method", head["method"]),
                                   ("spec SHA-256", Cell(head["spec_sha256"], "mono")),
                                   ("umpc version", head["umpc_version"])]
    d = b.design
    if d is not None:
        rows += [("horizon N", d.get("horizon"))]
        rows += [(name, _mat(d[name])) for name in ("K", "P", "K_f") if d.get(name) is not None]
        q = d["qp_size"]
        rows.append(("online QP size (variables / equalities / inequalities)",
                     f"{q['variables']} / {q['equalities']} / {q['inequalities']}"))
    if b.simulation is not None:
        m = b.simulation
        rows += [("simulation", f"{m['runs']} runs × {m['steps']} steps, seed {m['seed']}"),
                 ("x₀", _mat(m["x0"]) if isinstance(m["x0"], list)
                  else Cell(x0_phrase(m["x0"]), "")),
                 ("mission success rate", m["mission_success_rate"]),
                 ("mean closed-loop cost", m["mean_cost"])]
    hashes = {x["spec_sha256"] for x in (b.design, b.simulation, b.comparison, b.certificate)
              if x is not None}
    if len(hashes) > 1:
        s.notes.append("The artifacts in this folder come from different specs "
                       "(their spec_sha256 differ).")
    s.tables.append(_kv("problem", rows))
    s.tables.append(Table("artifacts", ["file", "kind", "created"], [
        [Cell(schemas.FILES[k], "mono"), Cell(x["kind"]), Cell(x["created"])]
        for k, x in (("design", b.design), ("simulation", b.simulation),
                     ("comparison", b.comparison), ("certificate", b.certificate)) if x]))
    return s


def _checks_table(caption: str, checks: list[dict[str, Any]]) -> Table:
    return Table(caption, ["", "check", "value", "detail"],
                 [[_ok(c["ok"]), Cell(c["name"]), Cell(_fmt(c.get("value")), "num"),
                   Cell(c.get("detail", ""))] for c in checks])


def _checks(b: Bundle) -> Section | None:
    s = Section("checks", "Assumption checks")
    if b.design is not None:
        checks = b.design["checks"]
        s.tables.append(_checks_table(f"design ({len(checks)} checks)", checks))
        s.verdict = (f"{sum(c['ok'] for c in checks)} of {len(checks)} design checks pass",
                     all(c["ok"] for c in checks))
        dp = b.design.get("dp")
        if dp:
            s.tables.append(Table("mwcc-dp policies on the grid", ["policy", "cost", "MWPS"], [
                [Cell(k), Cell(_fmt(v.get("cost")), "num"), Cell(_fmt(v.get("mwps")), "num")]
                for k, v in dp["policies"].items()]))
    if b.simulation is not None and b.simulation.get("closed_loop_checks"):
        s.tables.append(_checks_table("closed loop", b.simulation["closed_loop_checks"]))
    return s if s.tables else None


def _sets(b: Bundle, plane: Plane) -> Section | None:
    from umpc_cli.report.figures import Region, sets_figure, tightened_figure

    if b.design is None or b.n != 2 or not (plane.sets or plane.X is not None):
        return None
    s = Section("sets", "Sets", notes=list(plane.notes))
    box = _box(plane, [])
    if box is None:
        s.notes.append("No bounded set to draw.")
        return s
    names = ", ".join(plane.sets)
    s.figures.append(sets_figure("sets", _regions(plane, box), box, "Design sets",
                                 f"Design sets ({names}); unbounded sets are clipped to the "
                                 "plotting box.", labels=_pair(b)))
    if plane.layers:
        from umpc_cli.report.figures import polygon

        Xbox = _box(Plane({}, plane.X, [], []), [])
        if Xbox is not None:
            layers = [(k, V) for k, A, bb in plane.layers
                      if (V := polygon(A, bb, Xbox)) is not None]
            XV = polygon(*plane.X, Xbox)
            base = Region("X", XV, r"$\mathcal{X}$", filled=False) if XV is not None else None
            zoom = _tightening_zoom(plane, XV)
            s.figures.append(tightened_figure(
                "tightened", base, layers, Xbox, r"Tightened state constraints $\mathcal{X}_k$",
                "𝒳_k = {x : c_iᵀx ≤ 1 − f_(k,i)} for the state rows, k = 0 … N−1 (3.18); "
                "rows that involve u are tightened too but have no picture in the x-plane."
                + (" Right: zoom on the corner of 𝒳 nearest the origin (the framed box on the "
                   "left), where the margins f_(k,i) become visible." if zoom is not None
                   else ""), zoom=zoom, labels=_pair(b)))
    rows = []
    for name, (A, bb) in plane.sets.items():
        V = _bounded_vertices(A, bb)
        area = None if V is None else float(0.5 * abs(np.dot(V[:, 0], np.roll(V[:, 1], -1))
                                                       - np.dot(V[:, 1], np.roll(V[:, 0], -1))))
        rows.append([Cell(name), Cell(str(A.shape[0]), "num"), Cell(_fmt(area), "num")])
    s.tables.append(Table("sets in design.json", ["set", "inequalities", "area"], rows))
    return s


def _tightening_zoom(plane: Plane, XV: np.ndarray | None):  # noqa: ANN202
    """A box around the vertex of 𝒳 nearest the origin, 4× the largest tightening wide,
    when the tightening is too thin to see at the scale of 𝒳 (< 2 % of its size)."""
    if XV is None or not plane.layers:
        return None
    C, _ = plane.X
    f = 1.0 - plane.layers[-1][2]  # the last (largest) tightening of each state row
    depth = float(np.max(f / np.maximum(np.linalg.norm(C, axis=1), 1e-300)))
    span = float(np.max(XV.max(axis=0) - XV.min(axis=0)))
    if not 0 < depth < 0.02 * span:
        return None
    v = XV[np.argmin(np.linalg.norm(XV, axis=1))]
    inward = np.where(XV.mean(axis=0) >= v, 1.0, -1.0)  # the vertex sits near a box corner
    ends = np.array([v - 2.0 * depth * inward, v + 6.0 * depth * inward])
    return ends.min(axis=0), ends.max(axis=0)


def _sets_projected(b: Bundle) -> Section | None:
    """Sets of n ≥ 3 states: projections onto pairs of coordinates."""
    from umpc_cli.report.figures import (
        Region,
        bounding_box,
        polygon,
        projections_figure,
        set_label,
    )
    from umpc_cli.report.projections import pairs, project

    d = b.design
    if d is None or not b.n or b.n < 3:
        return None
    sets = {k: (np.asarray(S["A"], float), np.asarray(S["b"], float))
            for k, S in d["sets"].items() if S["A"] and len(S["A"][0]) == b.n}
    X = _state_rows(d, b.n)
    if not sets and X is None:
        return None
    from umpc_cli.report.figures import PALETTE

    lab = labels(b, "states")
    color = {k: PALETTE[i % len(PALETTE)] for i, k in enumerate(["X", *sets])}
    panels = []
    for i, j in pairs(b.n):
        proj = {k: project(A, bb, i, j) for k, (A, bb) in sets.items()}
        pX = project(*X, i, j, box=1e6) if X is not None else None
        far = (np.full(2, -1e6), np.full(2, 1e6))
        pts = [V for v in [*proj.values(), pX] if v is not None
               and (V := polygon(*v, far)) is not None and np.abs(V).max() < 1e5]
        if not pts:
            continue
        box = bounding_box(pts)
        regions = []
        if pX is not None and (V := polygon(*pX, box)) is not None:
            regions.append(Region("X", V, set_label("X"), filled=False, color=color["X"]))
        for k, v in proj.items():
            if v is not None and (V := polygon(*v, box)) is not None:
                regions.append(Region(k, V, set_label(k), dashed=k in ("R_u", "Z"),
                                      color=color[k]))
        panels.append((regions, box, (lab[i], lab[j])))
    if not panels:
        return None
    s = Section("sets", "Sets")
    s.figures.append(projections_figure(
        "sets-projections", panels, f"Design sets of the {b.n} states, projected",
        f"Projections of 𝒳 and of the design sets ({', '.join(sets)}) onto pairs of state "
        "coordinates (each drawn by its support function in 64 directions, so it contains the "
        "exact projection); a point inside every projection need not lie in the set."))
    s.tables.append(Table("sets in design.json", ["set", "inequalities"], [
        [Cell(k), Cell(str(A.shape[0]), "num")] for k, (A, _) in sets.items()]))
    return s


def _state_rows(d: dict[str, Any], n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """𝒳 = {x : c_iᵀx ≤ 1} from design.json's normalized rows that involve x only."""
    rows = _constraint_rows(d)
    if not isinstance(rows, dict) or "C" not in rows:
        return None
    C = np.asarray(rows["C"], float).reshape(-1, n)
    D = np.asarray(rows.get("D") or np.zeros((C.shape[0], 0)), float).reshape(C.shape[0], -1)
    state = np.all(D == 0, axis=1) & np.any(C != 0, axis=1)
    return (C[state], np.ones(int(state.sum()))) if state.any() else None


def _trajectories(b: Bundle, plane: Plane) -> Section | None:
    from umpc_cli.report.figures import norms_figure, series_grid, trajectories_figure

    t = b.trajectories
    if t is None:
        return None
    x, z = _subsample(t["x"]), (_subsample(t["z"]) if "z" in t else None)
    s = Section("trajectories", "Closed-loop trajectories")
    drawn = f"{x.shape[0]} of {t['x'].shape[0]} runs drawn"
    if b.n == 2:
        box = _box(plane, [x.reshape(-1, 2)])
        s.figures.append(trajectories_figure(
            "trajectories", _regions(plane, box), x, z, box, "Closed-loop state trajectories",
            f"Sampled closed-loop trajectories x_k over the sets ({drawn})"
            + ("; red dots: nominal z₀⁰(x_k) of up to 8 runs" if z is not None else "")
            + " (thesis Figs. 3.1, 4.1, 7.2).", labels=_pair(b)))
        if plane.X is None:
            s.notes.append("The constraint set 𝒳 is not drawn: design.json carries no "
                           "constraint rows (field constraints: {C, D}).")
    else:
        sb = _bounds(b.design, "state", b.n or x.shape[2])
        s.figures.append(series_grid("states", x, "x", sb, f"State trajectories ({drawn}).",
                                     ncols=5, names=labels(b, "states"), dt=dt_of(b)))
        if z is not None:
            s.figures.append(norms_figure("z-norm", z, x, "‖z₀⁰(x_k)‖₂ of the nominal initial "
                                          f"state and ‖x_k‖₂ per step ({drawn}; thesis Fig. 3.4).",
                                          dt=dt_of(b)))
    if "u" in t and t["u"].shape[2] > 0:
        u = _subsample(t["u"])
        s.figures.append(series_grid("inputs", u, "u", _bounds(b.design, "input", u.shape[2]),
                                     f"Input trajectories ({drawn}).", ncols=4,
                                     names=labels(b, "inputs") or None, dt=dt_of(b)))
    out = (b.design or {}).get("outputs")
    if out is not None and "u" in t:
        s.figures.append(_outputs_figure(t, out, drawn, b))
    tracking = (b.simulation or {}).get("tracking")
    if tracking is not None and "u" in t:
        s.figures.append(_tracking_figure(t, out, tracking, drawn, b))
    if b.design is None or "constraints" not in b.design:
        s.notes.append("Bounds are drawn only when design.json carries the constraint rows.")
    return s


def _outputs_figure(t: Any, out: dict[str, Any], drawn: str, b: Bundle) -> Any:  # noqa: ANN401
    """y_k = C x_k + D u_k, k = 0..T−1, with the box bounds of ``constraints.output``."""
    from umpc_cli.report.figures import series_grid

    C, D = np.asarray(out["C"], float), np.asarray(out["D"], float)
    y = _subsample(t["x"])[:, :-1] @ C.T + _subsample(t["u"]) @ D.T
    bounds: list[tuple[float | None, float | None]] = [(None, None)] * C.shape[0]
    if "set" in out:
        H, h = np.asarray(out["set"]["A"], float), np.asarray(out["set"]["b"], float)
        bounds = _bounds({"constraints": {"C": H / h[:, None], "D": np.zeros((h.size, 0))}},
                         "state", C.shape[0])
    return series_grid("outputs", y, "y", bounds, f"Output trajectories y = C x + D u "
                       f"({drawn}).", ncols=4, names=labels(b, "outputs") or None, dt=dt_of(b))


def _tracking_figure(t: Any, out: dict[str, Any] | None, tracking: dict[str, Any],  # noqa: ANN401
                     drawn: str, b: Bundle) -> Any:  # noqa: ANN401
    """The tracked outputs over time with the setpoint r and the admissible target y* of
    each piece of the schedule (simulation.json ``tracking``)."""
    from umpc_cli.report.figures import series_grid

    x, u = _subsample(t["x"]), _subsample(t["u"])
    n, m, T = x.shape[2], u.shape[2], u.shape[1]
    C = np.asarray(out["C"], float) if out is not None else np.eye(n)
    D = np.asarray(out["D"], float) if out is not None else np.zeros((n, m))
    idx = tracking.get("output_indices") or list(range(C.shape[0]))
    y = x[:, :-1] @ C[idx].T + u @ D[idx].T
    r, target = np.full((T, len(idx)), np.nan), np.full((T, len(idx)), np.nan)
    for seg in tracking["segments"]:
        r[seg["start"]:seg["end"]] = seg["r"]
        target[seg["start"]:seg["end"]] = seg["target"]["y_s"]
    kind = "outputs" if out is not None else "states"
    names = [labels(b, kind)[i] for i in idx] if labels(b, kind) else None
    return series_grid("tracking", y, "y", [(None, None)] * len(idx),
                       f"Tracked outputs with the setpoint r (black) and the admissible target "
                       f"y* the controller steers to (green, dotted; the target calculation "
                       f"of simulation.json tracking.targets) ({drawn}).", ncols=4,
                       names=names, dt=dt_of(b),
                       references=[(r[:, i], target[:, i]) for i in range(len(idx))])


def _bounds(design: dict[str, Any] | None, kind: str, d: int
            ) -> list[tuple[float | None, float | None]]:
    """Per-component box bounds from normalized rows with one nonzero entry."""
    out: list[list[float | None]] = [[None, None] for _ in range(d)]
    rows = _constraint_rows(design or {})
    if not isinstance(rows, dict):
        return [tuple(v) for v in out]
    C = np.asarray(rows.get("C", []), float)
    D = np.asarray(rows.get("D", []), float)
    if C.ndim != 2 or D.ndim != 2 or C.shape[0] != D.shape[0]:
        return [tuple(v) for v in out]
    own, other = (C, D) if kind == "state" else (D, C)
    for r in range(own.shape[0]):
        nz = np.flatnonzero(own[r])
        if nz.size == 1 and not np.any(other[r]) and nz[0] < d:
            i, c = nz[0], own[r, nz[0]]
            j, v = (0, 1.0 / c) if c < 0 else (1, 1.0 / c)
            old = out[i][j]
            out[i][j] = v if old is None else (max(old, v) if j == 0 else min(old, v))
    return [tuple(v) for v in out]


def cross_sections(design: dict[str, Any], N: int) -> list[np.ndarray] | None:
    """Vertices of ``S̃_k = ⊕_{j<k} A_Kʲ W`` for k = 0..N (3.11), from design.json's system,
    K and polytopic W; ``None`` when the artifact lacks them."""
    from scipy.spatial import ConvexHull

    from umpc_cli.core.sets.polytope import HPolytope

    W, sysm = design.get("disturbance_set"), design.get("system")
    if W is None or sysm is None or "K" not in design:
        return None
    A_K = np.asarray(sysm["A"], float) + np.asarray(sysm["B"], float) @ np.asarray(design["K"])
    V_W = HPolytope(np.asarray(W["A"], float), np.asarray(W["b"], float)).vertices()
    out, V, M = [np.zeros((1, 2))], np.zeros((1, 2)), np.eye(2)
    for _ in range(N):
        V = (V[:, None, :] + (V_W @ M.T)[None, :, :]).reshape(-1, 2)
        V = V[ConvexHull(V).vertices]
        out.append(V)
        M = M @ A_K
    return out


def _predicted_tube(b: Bundle, plane: Plane, step: int) -> Section | None:
    from umpc_cli.report.figures import predicted_tube_figure

    t, d = b.trajectories, b.design
    if d is None or "plan_centre" not in t:
        return None
    if (b.n or 0) >= 3:
        return _predicted_tube_projected(b, step)
    centres, nominal = t["plan_centre"], t["plan_nominal"]
    k = min(step, centres.shape[0] - 1)
    if not np.all(np.isfinite(centres[k])):
        return None
    N = centres.shape[1] - 1
    rigid = "S" in plane.sets
    if rigid:
        A, bb = plane.sets["S"]
        V = _bounded_vertices(A, bb)
        secs, around = ([V] * (N + 1), nominal[k]) if V is not None else (None, None)
        what = "rigid cross-sections z_j ⊕ 𝒮 around the nominal predictions"
    else:
        secs, around = cross_sections(d, N), centres[k]
        what = ("time-varying cross-sections S̃_j = ⊕_{i<j} A_Kⁱ𝒲 (3.11) around the centres "
                "z_j + s̄_j (3.12)")
    if secs is None:
        return None
    s = Section("tube", f"Predicted tube at step {k}")
    outer = _with_error_set(plane, secs)
    s.notes.append(f"Run 1 at closed-loop step {k}: the {what}; the square is the state the "
                   "closed loop actually reached one step later (it lies in the tube's next "
                   "cross-section)." if outer is None else
                   f"Run 1 at closed-loop step {k}, output feedback: the {what} are the tube "
                   "of the estimate x̂; dashed, the tube of the true state, each cross-section "
                   "⊕ 𝓔 (the certified estimation-error set, x = x̂ + e, e ∈ 𝓔). The square "
                   "is the true state reached one step later (in the dashed tube).")
    x_next = t["x"][0, k + 1] if t["x"].shape[1] > k + 1 else None
    regions = _regions(plane, _box(plane, [around, nominal[k]]))
    s.figures.append(predicted_tube_figure(
        "tube", around, nominal[k], secs, x_next, regions,
        rf"Predicted tube $\mathbf{{X}}_{{{N}}}$ at step {k} (thesis Fig. 3.2)",
        f"Predicted tube at closed-loop step {k}, run 1.", labels=_pair(b), outer=outer))
    return s


def _predicted_tube_projected(b: Bundle, step: int, i: int = 0, j: int = 1
                              ) -> Section | None:
    """n ≥ 3: the predicted tube projected onto (x_i, x_j) — centres, nominal predictions
    and the exact projections of the cross-sections S̃_k (3.11)."""
    from umpc_cli.report.figures import Region, polygon, predicted_tube_figure, set_label
    from umpc_cli.report.projections import project, projected_sections

    t, d = b.trajectories, b.design
    centres, nominal = t["plan_centre"], t["plan_nominal"]
    k = min(step, centres.shape[0] - 1)
    if not np.all(np.isfinite(centres[k])) or "S" in d["sets"]:
        return None
    N = centres.shape[1] - 1
    secs = projected_sections(d, N, i, j)
    if secs is None:
        return None
    c2, z2 = centres[k][:, [i, j]], nominal[k][:, [i, j]]
    x_next = t["x"][0, k + 1, [i, j]] if t["x"].shape[1] > k + 1 else None
    regions = []
    X = _state_rows(d, b.n)
    span = float(np.abs(c2).max()) * 10 + 1.0
    far = (np.full(2, -span), np.full(2, span))
    for name, (A, bb) in ([("X", X)] if X is not None else []) + [
            (k_, (np.asarray(S["A"], float), np.asarray(S["b"], float)))
            for k_, S in d["sets"].items() if S["A"] and len(S["A"][0]) == b.n]:
        pr = project(A, bb, i, j, box=1e6)
        if pr is not None and (V := polygon(*pr, far)) is not None:
            regions.append(Region(name, V, set_label(name), filled=name != "X"))
    lab = labels(b, "states")
    s = Section("tube", f"Predicted tube at step {k}")
    s.notes.append(f"Run 1 at closed-loop step {k}, projected onto ({lab[i]}, {lab[j]}): the "
                   "time-varying cross-sections S̃_j = ⊕_{l<j} A_Kˡ𝒲 (3.11) around the centres "
                   "z_j + s̄_j (3.12), projected exactly; the square is the state reached one "
                   "step later. The other coordinates are not shown.")
    s.figures.append(predicted_tube_figure(
        "tube", c2, z2, secs, x_next, regions,
        rf"Predicted tube $\mathbf{{X}}_{{{N}}}$ at step {k}, projected",
        f"Predicted tube at closed-loop step {k}, run 1, projected onto the first two states.",
        labels=(lab[i], lab[j])))
    return s


def _tube(b: Bundle, plane: Plane, step: int = 5) -> Section | None:
    from umpc_cli.report.figures import polygon, set_label, tube_figure

    t = b.trajectories
    if t is not None and (b.n or 0) >= 3:
        return _predicted_tube(b, plane, step)
    if t is None or b.n != 2 or "z" not in t:
        return None
    exact = _predicted_tube(b, plane, step)
    if exact is not None:
        return exact
    x, z = t["x"][0], t["z"][0]
    k = min(step, z.shape[0] - 1)
    s = Section("tube", f"Tube at step {k}")
    box = _box(plane, [x, z])
    section = None
    for name in ("S", "X_O"):
        if name in plane.sets:
            A, bb = plane.sets[name]
            span = float(np.abs(bb).max()) * 10 + 1.0
            V = polygon(A, bb, (np.full(2, -span), np.full(2, span)))
            if V is not None:
                section = (set_label(name), V)
                break
    rigid = "S" in plane.sets
    s.notes.append(
        "trajectories.npz stores, per closed-loop step j, the state x_j and the nominal "
        "z₀⁰(x_j) only, not the predicted sequence z_0 … z_N: the predicted tube of thesis "
        "Fig. 3.2 cannot be drawn exactly. Shown: run 1, its x_j and z₀⁰(x_j) (segments: the "
        "offset x_j − z₀⁰(x_j))" + (
            ", and the rigid cross-section z₀⁰(x_k) ⊕ 𝒮, which contains x_k." if rigid else
            ", and z₀⁰(x_k) ⊕ 𝒳_O for scale (𝒳_O outer-approximates the minimal RPI set, the "
            "limit of the time-varying cross-sections; it is not the cross-section at step k)."
            if section is not None else "."))
    s.figures.append(tube_figure(
        "tube", x, z, k, section, _regions(plane, box), box,
        "Nominal and closed-loop states, run 1",
        f"x_j and z₀⁰(x_j) of run 1; right: zoom on step k = {k}."))
    return s


def _domains(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import domains_figure

    c = b.comparison
    if c is None:
        return None
    s = Section("domains", "Compared methods")
    polys = {name: np.asarray(m["domain"]["vertices"], float)
             for name, m in c["methods"].items()
             if m.get("domain") and m["domain"].get("vertices")}
    point = isinstance(c["x0"], list)  # a law of x₀ has no one point to mark
    if polys and next(iter(polys.values())).shape[1] == 2 and (not point or len(c["x0"]) == 2):
        s.figures.append(domains_figure("domains", polys,
                                        np.asarray(c["x0"], float) if point else None,
                                        "Effective domains 𝒞_N (the states where the online "
                                        "problem is feasible) of the compared methods "
                                        "(thesis Fig. 3.1)."))
    rows = []
    for name, m in c["methods"].items():
        dom, st = m.get("domain") or {}, m.get("solve_time_s") or {}
        q = m.get("qp_size") or {"variables": "—", "equalities": "—", "inequalities": "—"}
        sup = (dom.get("support") or {}).get("values")
        rows.append([Cell(name), Cell(_fmt(dom.get("area")), "num"),
                     Cell(_fmt(None if sup is None else max(sup)), "num"),
                     Cell(f"{q['variables']} / {q['equalities']} / {q['inequalities']}", "num"),
                     Cell(_fmt(1e6 * st["median"] if st else None), "num"),
                     Cell(_fmt(1e6 * st["p95"] if st else None), "num"),
                     Cell(_fmt((m.get("closed_loop_cost") or {}).get("mean")), "num"),
                     Cell(m.get("note", ""))])
    s.tables.append(Table(f"{c['runs']} runs × {c['steps']} steps, seed {c['seed']}, same "
                          "disturbance samples", ["method", "area of 𝒞_N", "max_i h(𝒞_N, ±e_i)",
                                                  "QP vars / eqs / ineqs", "median solve [µs]",
                                                  "p95 solve [µs]",
                                                  "common cost Σ_k ℓ(x_k, u_k)", "note"], rows))
    s.notes.append("Common cost: the mean over runs of Σ_k ℓ(x_k, u_k) with the spec's stage "
                   "cost ℓ = xᵀQx + uᵀRu (with a reference: (x−x_s)ᵀQ(x−x_s) + "
                   "(u−u_s)ᵀR(u−u_s), from the target in force), computed from the "
                   "trajectories: the same for every method, unlike each method's own value "
                   "function.")
    return s


def _violations(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import violation_figure

    m = b.simulation
    if m is None:
        return None
    s = Section("violations", "Constraint violations")
    cc = m.get("chance_constraints") or {}
    series = []
    for label, key in (("state", "state"), ("input", "input"), ("input rate", "input_rate"),
                       ("output", "output"), ("mixed", "mixed")):
        if m.get(f"{key}_violation_rate") is None:
            continue
        rate = np.asarray(m[f"{key}_violation_rate"], float)
        iv = m.get(f"{key}_violation_interval") or {"lower": rate, "upper": rate}
        series.append((label, rate, np.asarray(iv["lower"], float), np.asarray(iv["upper"], float),
                       (cc.get(key) or {}).get("risk")))
    conf = next((v.get("confidence") for v in cc.values() if v.get("confidence")), None)
    s.figures.append(violation_figure("violations", series, conf,
                                      "Per-step fraction of runs outside the constraint set "
                                      "(dots), the exact Clopper–Pearson interval (band) and "
                                      "its upper bound (dotted), against the risk level ε."))
    if all(not np.any(r[1]) for r in series):
        s.notes.append(f"No run violated a constraint at any step. The dotted line is not a "
                       f"measured rate: it is the largest violation probability that "
                       f"{m['runs']} runs without a violation cannot rule out (the upper end "
                       "of the exact interval); more runs lower it.")
    rows = []
    for name, v in cc.items():
        if name == "mission":
            continue
        rows.append([Cell(name), Cell(_fmt(v.get("risk")), "num"),
                     Cell(_fmt(v.get("confidence")), "num"), Cell(_fmt(v.get("max_rate")), "num"),
                     Cell(_fmt(v.get("max_upper")), "num"), _ok(bool(v.get("met"))),
                     Cell(", ".join(map(str, v.get("failed_steps") or [])) or "—")])
    if rows:
        s.tables.append(Table("chance constraints P[violation at step k] ≤ ε",
                              ["constraint", "risk ε", "confidence", "max rate",
                               "max upper bound", "", "failed steps"], rows))
        s.verdict = ("every chance constraint met (upper bound ≤ ε)" if all(
            v.get("met") for k, v in cc.items() if k != "mission") else
            "a chance constraint is violated", all(v.get("met") for k, v in cc.items()
                                                   if k != "mission"))
    mission = cc.get("mission")
    if mission:
        s.tables.append(_kv("mission success (x_1 … x_T all in 𝒳)", [
            ("runs", m["runs"]), ("successes", mission.get("successes")),
            ("success rate", m["mission_success_rate"]),
            ("Clopper–Pearson interval", f"[{mission.get('lower', 0):.6g}, "
                                         f"{mission.get('upper', 1):.6g}]"),
            ("confidence", mission.get("confidence"))]))
    si, ui = m.get("state_violation_interval"), m.get("input_violation_interval")
    row_groups = [g for g in ("input_rate", "output", "mixed")
                  if m.get(f"{g}_violation_rate") is not None]

    def row_cells(k: int) -> list[Cell]:
        cells = []
        for g in row_groups:
            r, i = m[f"{g}_violation_rate"], m.get(f"{g}_violation_interval")
            cells += [Cell(_fmt(r[k]), "num"),
                      Cell(f"[{i['lower'][k]:.4g}, {i['upper'][k]:.4g}]" if i else "—", "num")]
        return cells

    s.tables.append(Table("per step", ["k", "state rate", "state interval", "input rate",
                                       "input interval",
                                       *[f"{g} {w}" for g in row_groups
                                         for w in ("rate", "interval")]], [
        [Cell(str(k + 1), "num"), Cell(_fmt(sr), "num"),
         Cell(f"[{si['lower'][k]:.4g}, {si['upper'][k]:.4g}]" if si else "—", "num"),
         Cell(_fmt(ur), "num"),
         Cell(f"[{ui['lower'][k]:.4g}, {ui['upper'][k]:.4g}]" if ui else "—", "num"),
         *row_cells(k)]
        for k, (sr, ur) in enumerate(zip(m["state_violation_rate"], m["input_violation_rate"],
                                         strict=True))], collapsed=True))
    return s


def _value(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import value_figure

    N = (b.design or {}).get("horizon") or "N"
    label = rf"$\bar V_{{{N}}}^0(x_k)$"
    s = Section("value", "Averaged value function")
    if b.simulation is not None and b.simulation.get("mean_value_per_step"):
        x0 = x0_phrase(b.simulation["x0"])
        s.figures.append(value_figure("value", {b.simulation["method"]: b.simulation[
            "mean_value_per_step"]}, label, f"Mean over the {b.simulation['runs']} simulated "
            f"runs from {x0} of the optimal value V_{N}⁰(x_k) per closed-loop step "
            "(thesis Fig. 3.3).", subtitle=f"simulate, {x0}"))
    if b.comparison is not None:
        curves = {k: m["mean_cost_per_step"] for k, m in b.comparison["methods"].items()
                  if m.get("mean_cost_per_step")}
        if curves:
            x0 = x0_phrase(b.comparison["x0"])
            s.figures.append(value_figure(
                "value-compare", curves, label, f"Averaged value function per step of each "
                f"compared method from {x0}, {b.comparison['runs']} runs with the same "
                "disturbance samples (thesis Fig. 3.3). Each method's own value: their cost "
                "definitions differ; comparison.json's closed_loop_cost ranks them by one "
                "stage cost.", subtitle=f"compare, {x0}"))
    return s if s.figures else None


def _vec(v: Any) -> str:  # noqa: ANN401
    return "(" + ", ".join(f"{float(e):.4g}" for e in np.ravel(v)) + ")"


STAGEWISE_LABELS = {
    "boole_mwps_bound": "lower bound on the MWPS from the stage probabilities (Boole: "
                        "1 − Σ_t (1 − P_t))",
    "stagewise_level_needed": "per-stage probability a stage-wise guarantee needs (7.8)",
    "min_stage_probability": "smallest per-stage probability of safety",
}


def _certificate(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import stagewise_figure

    c = b.certificate
    if c is None:
        return None
    s = Section("certificate", "Mission-wide probability of safety")
    decision = c.get("decision", "certified" if c["certified"] else "undecided")
    s.verdict = ({"certified": "certified: lower bound ≥ threshold",
                  "refuted": "refuted: upper bound < threshold"}.get(
                      decision, "undecided: lower bound < threshold ≤ upper bound"),
                 bool(c["certified"]))
    s.tables.append(_kv("certificate", [
        ("procedure", c.get("procedure")),
        ("missions", c["missions"]), ("successes", c["successes"]),
        ("estimate", c["estimate"]), ("confidence", c["confidence"]),
        ("lower bound", c["lower_bound"]), ("upper bound", c.get("upper_bound")),
        ("threshold", c["threshold"]), ("decision", decision),
        ("certified", _ok(c["certified"])), ("guarantee", c.get("guarantee"))]))
    what = c.get("certifies") or {}
    if what:
        s.tables.append(_kv("what is certified", [(k.replace("_", " "), v)
                                                  for k, v in what.items()]))
    g = c.get("method_guarantee")
    if g:
        s.tables.append(_kv("method's a-priori guarantee (not the empirical bound)",
                            list(g.items())))
    sw = c.get("stagewise") or {}
    if sw.get("stage_probabilities"):
        p = np.asarray(sw["stage_probabilities"], float)
        lo = np.asarray(sw.get("stage_lower", p), float)
        hi = np.asarray(sw.get("stage_upper", p), float)
        s.figures.append(stagewise_figure("stagewise", p, lo, hi,
                                          sw.get("stagewise_level_needed"),
                                          "Per-stage probability of safety with intervals "
                                          "and the stage-wise level of bound (7.8)."))
        s.tables.append(_kv("stage-wise", [(STAGEWISE_LABELS.get(k, k.replace("_", " ")), v)
                                           for k, v in sw.items() if not isinstance(v, list)]))
    return s


def _solver(b: Bundle) -> Section | None:
    s = Section("solver", "Solver statistics and timings")
    if b.simulation is not None:
        sol = b.simulation["solver"]
        st = sol["solve_time_s"]
        s.tables.append(_kv("online solver", [
            *[(f"status: {k}", v) for k, v in sol["status_counts"].items()],
            ("fallbacks", sol["fallbacks"]), ("solve time median [µs]", 1e6 * st["median"]),
            ("solve time p95 [µs]", 1e6 * st["p95"]), ("solve time max [µs]", 1e6 * st["max"])]))
        s.tables.append(_kv("simulate: wall time [s]",
                            _timings(b.simulation["timings_s"], 1.0)))
    if b.design is not None:
        s.tables.append(_kv("design: offline steps [ms]",
                            _timings(b.design["timings_s"], 1e3)))
    return s if s.tables else None


def _timings(t: dict[str, float], scale: float) -> list[tuple[str, Any]]:
    """The steps, then what the total holds: the steps plus ``other`` (loading, checks,
    writing: the part of the wall time no step covers), so the rows add up."""
    steps = [(k, scale * v) for k, v in t.items() if k != "total"]
    if "total" not in t:
        return steps
    other = scale * t["total"] - sum(v for _, v in steps)
    rows = steps + ([("other (not in the steps above)", other)] if other > 0 else [])
    return rows + [("total: wall time of the command" if other > 0 else
                    "total (steps overlap: less than their sum)", scale * t["total"])]


def build_sections(b: Bundle) -> list[Section]:
    """Every section the folder's artifacts support, in reading order."""
    plane = _plane(b.design) if b.n == 2 else Plane({}, None, [], [])
    sets = _sets(b, plane) if b.n == 2 else _sets_projected(b)
    parts = [overview(b), _summary(b), _checks(b), sets, _trajectories(b, plane),
             _tube(b, plane), _domains(b), _violations(b), _value(b), _certificate(b),
             _solver(b)]
    return [p for p in parts if p is not None]
