"""One verdict per command: computed once, here, and rendered by every output (exit code,
console, ``--json``, JUnit, the report's banner and summary sentence).

A verdict is a list of cases, each a *claim* the method makes about the run or an
*assumption* that claim rests on, and it is positive (exit 0) only when every case holds.
The rules:

1. **Design checks** (assumption): every check of the design passes, for every command
   that designs (a ✗ is a negative verdict, exit 1).
2. **Hard constraints** (claim, per group ``state``, ``input``, ``output``, ``mixed``): no violation
   at any step of any run, at any excess (a point 1e-15 outside counts).
3. **Chance constraints** (claim, per group with a risk ε): at no step does the exact
   one-sided Clopper–Pearson lower bound of the violation rate, at the run's confidence,
   exceed ε (the runs refute P[violation at step k] ≤ ε).
4. **Mission-wide safety** (claim, where the design claims an MWPS target S): the exact
   Clopper–Pearson upper bound of the mission success rate is not below S.
5. **Online problem solved at every step** (claim): a step whose online problem was not
   solved counts against the run, even though its fallback input was applied.
6. **Closed-loop checks** (claim): the method's properties along the trajectories (cost
   decrease (3.39), the error recursion of Theorem 4.1).
7. **w ∈ W** (assumption, for the methods whose guarantee assumes it: tube methods,
   smpc-prs): no drawn disturbance outside W. Runs outside it are *outside the
   assumptions*; when the law was asked for explicitly (``--disturbance``) or W is declared
   a confidence region (``disturbance.set_probability``), the case is a note: it stays in
   the verdict, and does not make it negative.
8. **Certificate** (claim, ``verify-mwps``): the lower confidence bound clears the threshold.
9. **Comparison**: every compared method has status ``ok`` (not refused, not failed).

Cases work on the artifact documents' plain fields (the contract's names), so a verdict
read back from ``simulation.json`` is the one the command computed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class Case:
    """One claim or assumption: ``ok``, and ``note`` when a failure is reported without
    making the verdict negative (rule 7, by request)."""

    claim: str
    ok: bool
    detail: str = ""
    kind: str = "claim"  # or "assumption"
    note: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {"claim": self.claim, "ok": self.ok, "detail": self.detail, "kind": self.kind,
                "note": self.note}


@dataclass(frozen=True, slots=True)
class Verdict:
    """All cases of a command; ``ok`` iff every case holds or is a note."""

    cases: tuple[Case, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return all(c.ok or c.note for c in self.cases)

    @property
    def reasons(self) -> list[Case]:
        """The failed cases that make the verdict negative."""
        return [c for c in self.cases if not c.ok and not c.note]

    @property
    def notes(self) -> list[Case]:
        """Failed cases reported but not counted (runs outside W by request)."""
        return [c for c in self.cases if not c.ok and c.note]

    def as_dict(self) -> dict[str, Any]:
        """``{ok, reasons: [{claim, detail}], notes, cases}`` (the artifacts' ``verdict``)."""
        return {"ok": self.ok,
                "reasons": [{"claim": c.claim, "detail": c.detail} for c in self.reasons],
                "notes": [{"claim": c.claim, "detail": c.detail} for c in self.notes],
                "cases": [c.as_dict() for c in self.cases]}

    def sentence(self) -> str:
        """One line: ``every claim holds …`` or the reasons."""
        if self.ok:
            tail = (f" (noted: {'; '.join(c.claim for c in self.notes)})" if self.notes
                    else "")
            return f"every claim and assumption holds ({len(self.cases)} checked){tail}"
        return "negative: " + "; ".join(f"{c.claim} — {c.detail}" for c in self.reasons)


def design_cases(checks: list[dict[str, Any]]) -> list[Case]:
    """Rule 1: each design check, an assumption."""
    return [Case(f"design check: {c['name']}", bool(c["ok"]), c.get("detail", ""),
                 "assumption") for c in checks]


def design_verdict(checks: list[dict[str, Any]]) -> Verdict:
    """``umpc design``: rule 1."""
    return Verdict(tuple(design_cases(checks)))


def _group_case(name: str, v: dict[str, Any], runs: int, excess: float | None) -> Case:
    risk = float(v.get("risk") or 0.0)
    failed = v.get("failed_steps") or []
    if risk == 0.0:
        what = f"{name} constraints: no violation in any run (hard)"
        detail = (f"violated at steps {failed}; largest per-step violation rate "
                  f"{v.get('max_rate'):.4g} of {runs} runs"
                  + (f", max excess {excess:.3g}" if excess else "")) if failed else ""
    else:
        conf = v.get("confidence")
        what = (f"{name} constraints: P[violation at step k] ≤ {risk:g} (exact one-sided "
                f"Clopper–Pearson lower bound at confidence {conf:g} ≤ ε)")
        detail = (f"the lower bound exceeds ε = {risk:g} at steps {failed} (largest rate "
                  f"{v.get('max_rate'):.4g} of {runs} runs)") if failed else ""
    return Case(what, bool(v.get("met")), detail)


def simulation_verdict(doc: dict[str, Any], design_checks: list[dict[str, Any]]) -> Verdict:
    """Rules 1–7 for a ``simulation.json`` document and the design it ran."""
    cases = design_cases(design_checks)
    runs = int(doc["runs"])
    chance = doc.get("chance_constraints") or {}
    excess = doc.get("max_excess") or {}
    for name in ("state", "input", "input_rate", "output", "mixed"):
        if name in chance:
            cases.append(_group_case(name, chance[name], runs, excess.get(name)))
    mission = chance.get("mission") or {}
    if "target" in mission:
        cases.append(Case(
            f"mission-wide safety: MWPS ≥ {mission['target']:.6g} not refuted (exact "
            f"Clopper–Pearson upper bound at confidence {mission['confidence']:g})",
            bool(mission["met"]),
            "" if mission["met"] else
            f"{mission['successes']} of {runs} runs safe: upper bound {mission['upper']:.6g} "
            f"< {mission['target']:.6g}"))
    counts = doc["solver"]["status_counts"]
    bad = {k: n for k, n in counts.items() if k != "optimal" and n}
    cases.append(Case("online problem solved at every step", not bad,
                      f"{sum(bad.values())} of {sum(counts.values())} steps not solved "
                      f"({bad}); the fallback input was applied" if bad else ""))
    for c in doc.get("closed_loop_checks") or []:
        cases.append(Case(c["name"], bool(c["ok"]), "" if c["ok"] else c.get("detail", "")))
    out = doc.get("disturbance_outside")
    if out is not None:
        cases.append(_outside_case(out, runs))
    return Verdict(tuple(cases))


def _outside_case(out: dict[str, Any], runs: int) -> Case:
    """Rule 7."""
    name = "w ∈ W at every step (assumption of the guarantee)"
    if not out["draws"]:
        return Case(name, True, "", "assumption")
    steps = [k for k, n in enumerate(out["steps"]) if n]
    detail = (f"outside the assumptions: {out['runs']} of {runs} runs drew w outside W "
              f"({out['draws']} draws, at steps {steps[:10]}{' …' if len(steps) > 10 else ''})")
    asked = out.get("source", "spec") != "spec"
    declared = out.get("set_probability") is not None
    if asked:
        detail += f", as asked ({out['source']})"
    elif declared:
        detail += f"; W is declared a confidence region of probability {out['set_probability']:g}"
    return Case(name, False, detail, "assumption", note=asked or declared)


def certificate_verdict(doc: dict[str, Any], design_checks: list[dict[str, Any]]) -> Verdict:
    """Rules 1 and 8 for a ``certificate.json`` document."""
    cases = design_cases(design_checks)
    cases.append(Case(
        f"MWPS ≥ {doc['threshold']:.6g} at confidence {doc['confidence']:g} "
        f"({doc.get('procedure', 'clopper-pearson')})", bool(doc["certified"]),
        "" if doc["certified"] else
        f"{doc.get('decision', 'undecided')}: lower bound {doc['lower_bound']:.6g} < "
        f"threshold {doc['threshold']:.6g}"))
    return Verdict(tuple(cases))


def comparison_verdict(methods: dict[str, dict[str, Any]]) -> Verdict:
    """Rule 9: one case per compared method."""
    return Verdict(tuple(Case(f"{name}: {e.get('status', 'ok')}", e.get("status") == "ok",
                              e.get("reason", "")) for name, e in methods.items()))
