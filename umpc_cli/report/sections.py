"""The sections of a report: tables and figures built from a :class:`Bundle`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from umpc_cli.report import schemas
from umpc_cli.report.bundle import MAX_DRAWN_RUNS, Bundle, Cell, Section, Table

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
    return str(v)


def _mat(M: Any) -> Cell:  # noqa: ANN401
    return Cell(np.array2string(np.asarray(M, dtype=float), precision=4, suppress_small=True,
                                max_line_width=110), "mono")


def _ok(ok: bool) -> Cell:
    return Cell("✓ pass" if ok else "✗ fail", "pass" if ok else "fail")


def _kv(caption: str, rows: list[tuple[str, Any]], collapsed: bool = False) -> Table:
    return Table(caption, ["quantity", "value"],
                 [[Cell(k), v if isinstance(v, Cell) else Cell(_fmt(v), "num")] for k, v in rows],
                 collapsed)


# --- plane geometry (n = 2) ------------------------------------------------------------


@dataclass
class Plane:
    """The 2-D sets of a design: design sets, the constraint set 𝒳 and tightened 𝒳_k."""

    sets: dict[str, tuple[np.ndarray, np.ndarray]]
    X: tuple[np.ndarray, np.ndarray] | None
    layers: list[tuple[int, np.ndarray, np.ndarray]]
    notes: list[str]


def _plane(design: dict[str, Any] | None) -> Plane:
    """Reconstruct 𝒳 and 𝒳_k = {x : c_iᵀx ≤ 1 − f_(k,i)} (3.18) where the artifact allows."""
    if design is None:
        return Plane({}, None, [], [])
    sets = {k: (np.asarray(S["A"], float), np.asarray(S["b"], float))
            for k, S in design["sets"].items() if S["A"] and len(S["A"][0]) == 2}
    notes: list[str] = []
    X, layers = None, []
    rows, tight = design.get("constraints"), design["tightening"]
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
    s = Section("summary", "Problem summary")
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
                 ("x₀", _mat(m["x0"])), ("mission success rate", m["mission_success_rate"]),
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
                                 "plotting box."))
    if plane.layers:
        from umpc_cli.report.figures import polygon

        Xbox = _box(Plane({}, plane.X, [], []), [])
        if Xbox is not None:
            layers = [(k, V) for k, A, bb in plane.layers
                      if (V := polygon(A, bb, Xbox)) is not None]
            XV = polygon(*plane.X, Xbox)
            base = Region("X", XV, r"$\mathcal{X}$", filled=False) if XV is not None else None
            s.figures.append(tightened_figure(
                "tightened", base, layers, Xbox, r"Tightened state constraints $\mathcal{X}_k$",
                "𝒳_k = {x : c_iᵀx ≤ 1 − f_(k,i)} for the state rows, k = 0 … N−1 (3.18); "
                "rows that involve u are tightened too but have no picture in the x-plane."))
    rows = []
    for name, (A, bb) in plane.sets.items():
        V = _bounded_vertices(A, bb)
        area = None if V is None else float(0.5 * abs(np.dot(V[:, 0], np.roll(V[:, 1], -1))
                                                       - np.dot(V[:, 1], np.roll(V[:, 0], -1))))
        rows.append([Cell(name), Cell(str(A.shape[0]), "num"), Cell(_fmt(area), "num")])
    s.tables.append(Table("sets in design.json", ["set", "inequalities", "area"], rows))
    return s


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
            + " (thesis Figs. 3.1, 4.1, 7.2)."))
        if plane.X is None:
            s.notes.append("The constraint set 𝒳 is not drawn: design.json carries no "
                           "constraint rows (field constraints: {C, D}).")
    else:
        sb = _bounds(b.design, "state", b.n or x.shape[2])
        s.figures.append(series_grid("states", x, "x", sb, f"State trajectories ({drawn}).",
                                     ncols=5))
        if z is not None:
            s.figures.append(norms_figure("z-norm", z, x, "‖z₀⁰(x_k)‖₂ of the nominal initial "
                                          f"state and ‖x_k‖₂ per step ({drawn}; thesis Fig. 3.4)."))
    if "u" in t and t["u"].shape[2] > 0:
        u = _subsample(t["u"])
        s.figures.append(series_grid("inputs", u, "u", _bounds(b.design, "input", u.shape[2]),
                                     f"Input trajectories ({drawn}).", ncols=4))
    if b.design is None or "constraints" not in b.design:
        s.notes.append("Bounds are drawn only when design.json carries the constraint rows.")
    return s


def _bounds(design: dict[str, Any] | None, kind: str, d: int
            ) -> list[tuple[float | None, float | None]]:
    """Per-component box bounds from normalized rows with one nonzero entry."""
    out: list[list[float | None]] = [[None, None] for _ in range(d)]
    rows = (design or {}).get("constraints")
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
    s.notes.append(f"Run 1 at closed-loop step {k}: the {what}; the square is the state the "
                   "closed loop actually reached one step later (it lies in the tube's next "
                   "cross-section).")
    x_next = t["x"][0, k + 1] if t["x"].shape[1] > k + 1 else None
    regions = _regions(plane, _box(plane, [around, nominal[k]]))
    s.figures.append(predicted_tube_figure(
        "tube", around, nominal[k], secs, x_next, regions,
        rf"Predicted tube $\mathbf{{X}}_{{{N}}}$ at step {k} (thesis Fig. 3.2)",
        f"Predicted tube at closed-loop step {k}, run 1."))
    return s


def _tube(b: Bundle, plane: Plane, step: int = 5) -> Section | None:
    from umpc_cli.report.figures import polygon, set_label, tube_figure

    t = b.trajectories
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
    if polys and len(c["x0"]) == 2:
        s.figures.append(domains_figure("domains", polys, np.asarray(c["x0"], float),
                                        "Effective domains 𝒞_N (the states where the online "
                                        "problem is feasible) of the compared methods "
                                        "(thesis Fig. 3.1)."))
    rows = []
    for name, m in c["methods"].items():
        dom, st, q = m.get("domain") or {}, m.get("solve_time_s") or {}, m["qp_size"]
        sup = (dom.get("support") or {}).get("values")
        rows.append([Cell(name), Cell(_fmt(dom.get("area")), "num"),
                     Cell(_fmt(None if sup is None else max(sup)), "num"),
                     Cell(f"{q['variables']} / {q['equalities']} / {q['inequalities']}", "num"),
                     Cell(_fmt(1e6 * st["median"] if st else None), "num"),
                     Cell(_fmt(1e6 * st["p95"] if st else None), "num"), Cell(m.get("note", ""))])
    s.tables.append(Table(f"{c['runs']} runs × {c['steps']} steps, seed {c['seed']}, same "
                          "disturbance samples", ["method", "area of 𝒞_N", "max_i h(𝒞_N, ±e_i)",
                                                  "QP vars / eqs / ineqs", "median solve [µs]",
                                                  "p95 solve [µs]", "note"], rows))
    return s


def _violations(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import violation_figure

    m = b.simulation
    if m is None:
        return None
    s = Section("violations", "Constraint violations")
    cc = m.get("chance_constraints") or {}
    series = []
    for label, key in (("state", "state"), ("input", "input")):
        rate = np.asarray(m[f"{key}_violation_rate"], float)
        iv = m.get(f"{key}_violation_interval") or {"lower": rate, "upper": rate}
        series.append((label, rate, np.asarray(iv["lower"], float), np.asarray(iv["upper"], float),
                       (cc.get(key) or {}).get("risk")))
    conf = next((v.get("confidence") for v in cc.values() if v.get("confidence")), None)
    s.figures.append(violation_figure("violations", series, conf,
                                      "Per-step fraction of runs outside the constraint set, "
                                      "with Clopper–Pearson intervals, against the risk level ε."))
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
    s.tables.append(Table("per step", ["k", "state rate", "state interval", "input rate",
                                       "input interval"], [
        [Cell(str(k + 1), "num"), Cell(_fmt(sr), "num"),
         Cell(f"[{si['lower'][k]:.4g}, {si['upper'][k]:.4g}]" if si else "—", "num"),
         Cell(_fmt(ur), "num"),
         Cell(f"[{ui['lower'][k]:.4g}, {ui['upper'][k]:.4g}]" if ui else "—", "num")]
        for k, (sr, ur) in enumerate(zip(m["state_violation_rate"], m["input_violation_rate"],
                                         strict=True))], collapsed=True))
    return s


def _value(b: Bundle) -> Section | None:
    from umpc_cli.report.figures import value_figure

    N = (b.design or {}).get("horizon") or "N"
    label = rf"$\bar V_{{{N}}}^0(x_k)$"
    s = Section("value", "Averaged value function")
    if b.simulation is not None and b.simulation.get("mean_value_per_step"):
        s.figures.append(value_figure("value", {b.simulation["method"]: b.simulation[
            "mean_value_per_step"]}, label, f"Mean over runs of the optimal value V_{N}⁰(x_k) "
            "per closed-loop step (thesis Fig. 3.3)."))
    if b.comparison is not None:
        curves = {k: m["mean_cost_per_step"] for k, m in b.comparison["methods"].items()
                  if m.get("mean_cost_per_step")}
        if curves:
            s.figures.append(value_figure("value-compare", curves, label,
                                          "Averaged value function per step of each compared "
                                          "method, same disturbance samples (thesis Fig. 3.3)."))
    return s if s.figures else None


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
        s.tables.append(_kv("stage-wise", [(k.replace("_", " "), v) for k, v in sw.items()
                                           if not isinstance(v, list)]))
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
        s.tables.append(_kv("simulation timings [s]", list(b.simulation["timings_s"].items())))
    if b.design is not None:
        s.tables.append(_kv("offline design timings [ms]",
                            [(k, 1e3 * v) for k, v in b.design["timings_s"].items()]))
    return s if s.tables else None


def build_sections(b: Bundle) -> list[Section]:
    """Every section the folder's artifacts support, in reading order."""
    plane = _plane(b.design) if b.n == 2 else Plane({}, None, [], [])
    parts = [_summary(b), _checks(b), _sets(b, plane), _trajectories(b, plane),
             _tube(b, plane), _domains(b), _violations(b), _value(b), _certificate(b),
             _solver(b)]
    return [p for p in parts if p is not None]
