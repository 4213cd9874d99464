"""The report's first section: the verdict, what was designed, simulated and certified, in
words, and the key numbers — for a reader who reads nothing else."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from umpc_cli.core.initial_state import interval_product
from umpc_cli.report.bundle import Bundle, Cell, Section, Table, dt_of

METHOD_WORDS = {  # what each method is, for the summary sentence (thesis chapters)
    "nominal": "nominal MPC (no disturbance handling)",
    "tube-tvcs": "robust tube MPC with time-varying tube cross-sections (thesis ch. 3)",
    "tube-chisci": "robust constraint-tightening MPC of Chisci et al. (thesis ch. 3)",
    "tube-mayne-langson": "robust tube MPC of Mayne and Langson (thesis ch. 3)",
    "tube-rigid": "robust rigid-tube MPC (thesis ch. 3)",
    "smpc-ppi": "stochastic MPC with probabilistic invariant sets (thesis ch. 4)",
    "smpc-prs": "stochastic MPC with probabilistic reachable sets (thesis ch. 5)",
    "smpc-mwps": "scenario-based stochastic MPC for mission-wide safety (thesis ch. 7)",
    "mwcc-dp": "mission-wide chance-constrained control by dynamic programming (thesis ch. 6)",
}


def _vec(v: Any, names: list[str] | None = None) -> str:  # noqa: ANN401
    vals = [f"{float(e):.4g}" for e in np.ravel(v)]
    if names and len(names) == len(vals) and any(not _default(n, i) for i, n in
                                                  enumerate(names)):
        parts = []
        for n, x in zip(names, vals, strict=True):
            name, _, unit = n.partition(" [")
            parts.append(f"{name} = {x}" + (f" {unit.rstrip(']')}" if unit else ""))
        return "(" + ", ".join(parts) + ")"
    return "(" + ", ".join(vals) + ")"


def x0_phrase(v: Any, names: list[str] | None = None) -> str:  # noqa: ANN401
    """``x₀ = (…)`` for a point, ``x₀ ~ uniform on the box […] × […]`` (or on a polytope,
    or drawn from k samples of a file) for a law of initial states."""
    if not isinstance(v, dict):
        return f"x₀ = {_vec(v, names)}"
    if isinstance(v.get("uniform"), dict):
        S = v["uniform"]
        if isinstance(S.get("box"), dict):
            box = S["box"]
            product = interval_product(box.get("lower", []), box.get("upper", []))
            return f"x₀ ~ uniform on the box {product}"
        kind = next(iter(S), "set")
        extra = (f" with {len(S['vertices'])} vertices" if kind == "vertices"
                 else f" of {len(S['polytope'].get('b', []))} inequalities"
                 if kind == "polytope" and isinstance(S.get("polytope"), dict) else "")
        return f"x₀ ~ uniform on a {'polytope' if kind == 'vertices' else kind}{extra}"
    if isinstance(v.get("samples"), dict):
        smp = v["samples"]
        rows = f"{smp['rows']} " if "rows" in smp else ""
        src = f" of {smp['file']}" if "file" in smp else ""
        return f"x₀ drawn with replacement from the {rows}samples{src}"
    if isinstance(v.get("given"), dict):
        return f"x₀ given per run ({v['given'].get('rows', '?')} states)"
    return f"x₀ drawn as {json.dumps(v)}"


def _default(name: str, i: int) -> bool:
    return name in ("", f"x{i + 1}", f"u{i + 1}")


def _names(b: Bundle, kind: str) -> list[str]:
    doc = next((d for d in (b.design, b.simulation) if d and d.get("names")), None)
    if doc is None:
        return []
    names = list(doc["names"].get(kind) or [])
    units = list((doc.get("units") or {}).get(kind) or [])
    return [f"{n} [{u}]" if u else n for n, u in zip(names, units + [""] * len(names),
                                                     strict=False)]


def _dist(d: Any) -> str:  # noqa: ANN401
    """``gaussian (mean [0, 0], cov {"eye": 2, "scale": 0.04})`` from a spec block."""
    if not isinstance(d, dict):
        return str(d)
    if "distribution" in d and isinstance(d["distribution"], dict):
        d = d["distribution"]
    kind = d.get("type", "as in the spec")
    rest = {k: v for k, v in d.items() if k != "type"}
    return kind + (f" ({', '.join(f'{k} {json.dumps(v)}' for k, v in rest.items())})"
                   if rest else "")


def _seconds(steps: int, dt: float | None) -> str:
    return f" ({steps * dt:.4g} s at dt = {dt:g} s)" if dt else ""


def _design_part(b: Bundle, verdicts: list[tuple[str, bool]], words: list[str],
                 rows: list[tuple[str, str]], dt: float | None) -> None:
    d = b.design
    head = next(x for x in (b.design, b.simulation, b.comparison, b.certificate) if x)
    method = head["method"]
    states = _names(b, "states")
    what = METHOD_WORDS.get(method, method)
    n = b.n
    sys_words = (f"a system of {n} states" + (f" ({', '.join(states)})" if states and any(
        not _default(s.split(" [")[0], i) for i, s in enumerate(states)) else "")
                 if n else "the system")
    if d is None:
        words.append(f"Method: {what}" + (f", for {sys_words}." if n else "."))
        return
    checks = d["checks"]
    ok = sum(c["ok"] for c in checks)
    verdicts.append((f"design: {ok} of {len(checks)} assumption checks pass",
                     ok == len(checks)))
    N = d.get("horizon")
    words.append(f"Designed: {what}, for {sys_words}, prediction horizon N = {N}"
                 f"{_seconds(N, dt) if N else ''}. Every assumption the method needs was "
                 "checked numerically" + (", and each holds." if ok == len(checks) else
                                           f"; {len(checks) - ok} fail (see Assumption "
                                           "checks)."))
    rows.append(("design assumption checks", f"{ok} of {len(checks)} pass"))
    q = d["qp_size"]
    rows.append(("online problem size", f"{q['variables']} variables, "
                                        f"{q['inequalities']} inequalities"))


def _simulation_part(b: Bundle, verdicts: list[tuple[str, bool]], words: list[str],
                     rows: list[tuple[str, str]], dt: float | None) -> None:
    m = b.simulation
    if m is None:
        return
    R, T = m["runs"], m["steps"]
    sv, uv = np.asarray(m["state_violation_rate"]), np.asarray(m["input_violation_rate"])
    cc = {k: v for k, v in (m.get("chance_constraints") or {}).items() if k != "mission"}
    mission = (m.get("chance_constraints") or {}).get("mission") or {}
    checks = m.get("closed_loop_checks") or []
    x0 = x0_phrase(m["x0"], _names(b, "states"))
    text = f"Simulated: {R} closed-loop runs of {T} steps{_seconds(T, dt)} from {x0}. "
    rows_of = {g: np.asarray(m[f"{g}_violation_rate"]) for g in ("input_rate", "output", "mixed")
               if m.get(f"{g}_violation_rate") is not None}
    names = ["state", "input", *rows_of]
    groups = ", ".join(names[:-1]) + f" or {names[-1]}"
    if not sv.any() and not uv.any() and not any(r.any() for r in rows_of.values()):
        text += f"No run left the {groups} constraint set at any step"
        ok = True
    else:
        text += (f"The state constraints were violated at up to {sv.max(initial=0):.3g} of "
                 f"the runs per step, the input constraints at up to {uv.max(initial=0):.3g}"
                 + "".join(f", the {g} constraints at up to {r.max(initial=0):.3g}"
                           for g, r in rows_of.items()))
        ok = False
    if cc:
        met = all(v.get("met") for v in cc.values())
        text += ("; every constraint group holds at every step (hard: no violation; chance: "
                 "P[violation] ≤ ε not refuted)" if met else
                 "; a constraint group does not hold (see Constraint violations)")
        ok = met
    text += "."
    if mission:
        text += (f" {mission.get('successes')} of {R} runs stayed in 𝒳 throughout (the "
                 f"fraction of safe missions lies in [{mission.get('lower', 0):.4g}, "
                 f"{mission.get('upper', 1):.4g}] with {mission.get('confidence', 0.99):.0%} "
                 "confidence).")
    v = m.get("verdict")
    if v is not None:  # the command's own verdict: the banner and this sentence render it
        ok = bool(v["ok"])
        text += (" Verdict: every claim and every assumption behind it held"
                 f" ({len(v.get('cases') or [])} checked)." if ok else
                 " Verdict: negative — " + "; ".join(f"{r['claim']}: {r['detail']}"
                                                    for r in v["reasons"]) + ".")
        if v.get("notes"):
            text += " Noted (not counted): " + "; ".join(
                f"{r['claim']}: {r['detail']}" for r in v["notes"]) + "."
        words.append(text)
        verdicts.append(("closed loop: " + ("every claim holds" if ok else
                                            f"{len(v['reasons'])} claim(s) or assumption(s) "
                                            "fail"), ok))
    else:
        if checks:
            bad = [c["name"] for c in checks if not c["ok"]]
            text += (" Closed-loop checks: all pass." if not bad else
                     f" Closed-loop checks failing: {', '.join(bad)}.")
            ok = ok and not bad
        words.append(text)
        verdicts.append(("closed loop: constraints " + ("respected" if ok else
                                                        "need attention"), ok))
    rows += [("largest per-step violation rate (state / input)",
              f"{sv.max(initial=0):.4g} / {uv.max(initial=0):.4g}"),
             ("mission success rate", f"{m['mission_success_rate']:.4g}"),
             ("mean closed-loop cost Σ_k ℓ(x_k, u_k)", f"{m['mean_cost']:.6g}"),
             ("median online solve time", f"{1e6 * m['solver']['solve_time_s']['median']:.3g} µs")]


def _certificate_part(b: Bundle, verdicts: list[tuple[str, bool]], words: list[str],
                      rows: list[tuple[str, str]], dt: float | None) -> None:
    c = b.certificate
    if c is None:
        return
    what = c.get("certifies") or {}
    L = what.get("length", c.get("mission_length"))
    x0 = what.get("x0")
    start = (f"started at x₀ = {_vec(x0, _names(b, 'states'))}" if isinstance(x0, list)
             else f"started from {x0_phrase(x0)}" if x0 is not None else "")
    dist = what.get("disturbance")
    decision = c.get("decision", "certified" if c["certified"] else "undecided")
    text = ("Certified quantity: the mission-wide probability of safety (MWPS) — the "
            f"probability that a mission of {L} steps{_seconds(L, dt) if L else ''}"
            + (f", {start}" if start else "")
            + (f", with disturbances drawn as {_dist(dist)}" if dist else "")
            + f", keeps the state in the constraint set at every step, under "
              f"{what.get('method', c['method'])}"
            + (f" (design seed {what['design_seed']})" if "design_seed" in what else "")
            + f". Of {c['missions']} simulated missions {c['successes']} were safe: with "
              f"{c['confidence']:.0%} confidence the MWPS is at least {c['lower_bound']:.4g}"
            + (f" and at most {c['upper_bound']:.4g}" if c.get("upper_bound") is not None
               else "")
            + f" ({c.get('procedure', 'clopper-pearson')}). Against the threshold "
              f"{c['threshold']:.4g}" + (f" ({c['threshold_source']})"
                                         if c.get("threshold_source") else "")
            + f" the decision is: {decision}.")
    g = c.get("method_guarantee")
    if g and g.get("statement"):
        text += f" Apart from this empirical bound, the method's own guarantee: {g['statement']}."
    words.append(text)
    verdicts.append((f"certificate: {decision} (MWPS ≥ {c['lower_bound']:.4g} at "
                     f"{c['confidence']:.0%} confidence, threshold {c['threshold']:.4g})",
                     bool((c.get("verdict") or {}).get("ok", decision == "certified"))))
    rows += [("MWPS lower bound (certificate)", f"{c['lower_bound']:.6g}"),
             ("threshold", f"{c['threshold']:.6g}"), ("decision", decision)]


def _comparison_part(b: Bundle, words: list[str],
                     verdicts: list[tuple[str, bool]] | None = None) -> None:
    c = b.comparison
    if c is None:
        return
    v = c.get("verdict")
    if v is not None and verdicts is not None:
        verdicts.append(("comparison: every method ran and held" if v["ok"] else
                         "comparison: " + ", ".join(r["claim"] for r in v["reasons"]),
                         bool(v["ok"])))
    costs = {k: (m.get("closed_loop_cost") or {}).get("mean")
             for k, m in c["methods"].items()}
    ranked = sorted((v, k) for k, v in costs.items() if v is not None)
    out = [k for k, v in costs.items() if v is None]
    text = (f"Compared {len(c['methods'])} methods on the same {c['runs']} disturbance "
            f"sequences from {x0_phrase(c['x0'], _names(b, 'states'))}")
    if ranked:
        text += (": by the common closed-loop cost Σ_k ℓ(x_k, u_k), cheapest first, "
                 + ", ".join(f"{k} {v:.6g}" for v, k in ranked))
    refused = {k: m.get("reason", "") for k, m in c["methods"].items()
               if m.get("status", "ok") != "ok"}
    if refused:  # comparison.json says why, per method
        text += "; " + "; ".join(f"{k} {c['methods'][k]['status']}: {r.splitlines()[0]}"
                                 for k, r in refused.items())
    elif out:
        text += f"; x₀ lies outside the feasible set of {', '.join(out)}"
    words.append(text + ".")


def overview(b: Bundle) -> Section:
    """Section ``overview``: verdict, a paragraph per artifact, the key numbers."""
    dt = dt_of(b)
    verdicts: list[tuple[str, bool]] = []
    words: list[str] = []
    rows: list[tuple[str, str]] = []
    _design_part(b, verdicts, words, rows, dt)
    _simulation_part(b, verdicts, words, rows, dt)
    _comparison_part(b, words, verdicts)
    _certificate_part(b, verdicts, words, rows, dt)
    s = Section("overview", "Summary")
    if verdicts:
        ok = all(v for _, v in verdicts)
        s.verdict = (("all good — " if ok else "attention — ")
                     + " · ".join(t for t, _ in verdicts), ok)
    s.paragraphs.extend(words)
    if rows:
        s.tables.append(Table("key numbers", ["quantity", "value"],
                              [[Cell(k), Cell(v, "num")] for k, v in rows]))
    return s
