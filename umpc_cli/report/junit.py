"""JUnit XML of an artifact's checks, for CI systems that show test reports (``--junit``).

One ``<testcase>`` per check: the assumption checks of ``design.json``; for
``simulation.json`` and ``certificate.json`` one per claim and per assumption of the
command's verdict (design checks, each constraint group, mission safety, solved steps,
closed-loop checks, w ∈ W, the certificate). A failed case is a ``<failure>`` with its
detail, so GitLab, GitHub and Jenkins render pass/fail per check; the file fails exactly
when the verdict, and so the exit code, does.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class Case:
    """One test case: ``ok`` or a failure with ``message`` (one line) and ``detail``."""

    name: str
    ok: bool
    message: str = ""
    detail: str = ""


def design_cases(doc: dict[str, Any]) -> list[Case]:
    """Every assumption check of the design."""
    return [Case(c["name"], bool(c["ok"]), c.get("detail", ""), _value(c)) for c in doc["checks"]]


def verdict_cases(doc: dict[str, Any]) -> list[Case]:
    """One test case per claim and per assumption of the artifact's verdict
    (:mod:`umpc_cli.core.verification.verdict`), failing exactly when it counts against the
    verdict; a note (runs outside W by request) passes with its detail in system-out."""
    return [Case(c["claim"], bool(c["ok"] or c.get("note")), c.get("detail", ""),
                 f"{c.get('kind', 'claim')}" + (" (noted, not counted)" if c.get("note") else ""))
            for c in doc["verdict"]["cases"]]


def simulation_cases(doc: dict[str, Any]) -> list[Case]:
    """The verdict's cases (:func:`verdict_cases`); for an artifact written before verdicts,
    each constraint group's per-step verdict (chance: the exact interval's lower end
    ≤ risk; hard: risk 0), each closed-loop check, the online solver's outcomes, and the
    mission success rate as a suite property (reported, not judged: ``verify-mwps``
    certifies it)."""
    if doc.get("verdict"):
        return verdict_cases(doc)
    cases = []
    for name, v in (doc.get("chance_constraints") or {}).items():
        if name == "mission":
            continue
        risk = v.get("risk")
        what = ("no violation in any run" if not risk else
                f"P[violation at step k] ≤ {risk:g} at confidence {v.get('confidence')}")
        failed = v.get("failed_steps") or []
        cases.append(Case(f"{name} constraints: {what}", bool(v.get("met")),
                          f"violated at steps {failed}" if failed else "",
                          f"largest per-step violation rate {v.get('max_rate')}, upper "
                          f"bound {v.get('max_upper')}"))
    for c in doc.get("closed_loop_checks") or []:
        cases.append(Case(c["name"], bool(c["ok"]), c.get("detail", ""), _value(c)))
    counts = doc["solver"]["status_counts"]
    steps = sum(counts.values())
    bad = {k: v for k, v in counts.items() if k != "optimal" and v}
    cases.append(Case("online problem solved at every step", not bad,
                      f"{sum(bad.values())} of {steps} steps not solved: {bad}" if bad else "",
                      f"{steps} steps, {doc['solver']['fallbacks']} by a fallback solver"))
    return cases


def certificate_cases(doc: dict[str, Any]) -> list[Case]:
    """The certificate: MWPS ≥ threshold at the confidence level (and, from the verdict,
    the design checks it rests on)."""
    if doc.get("verdict"):
        return verdict_cases(doc)
    decision = doc.get("decision", "certified" if doc["certified"] else "undecided")
    return [Case(
        f"MWPS ≥ {doc['threshold']:.6g} at confidence {doc['confidence']:g} "
        f"({doc.get('procedure', 'clopper-pearson')})", bool(doc["certified"]),
        f"{decision}: lower bound {doc['lower_bound']:.6g} < threshold {doc['threshold']:.6g}",
        f"{doc['successes']} of {doc['missions']} missions safe; bounds "
        f"[{doc['lower_bound']:.6g}, {doc.get('upper_bound', 1.0):.6g}]")]


def comparison_cases(doc: dict[str, Any]) -> list[Case]:
    """One case per compared method: ok, or refused/failed with the reason."""
    return verdict_cases(doc)


CASES = {"design": design_cases, "simulation": simulation_cases,
         "mwps-certificate": certificate_cases, "comparison": comparison_cases}
"""The cases of each artifact kind."""


def _value(c: dict[str, Any]) -> str:
    return "" if c.get("value") is None else f"value {c['value']:.6g}"


def junit_xml(doc: dict[str, Any], seconds: float = 0.0) -> bytes:
    """The JUnit XML (one ``<testsuite>``) of an artifact document."""
    props = {k: str(doc[k]) for k in ("spec_sha256", "umpc_version", "method",
                                      "mission_success_rate") if k in doc}
    return _xml(f"umpc {doc['kind']}: {doc['spec_name']} · {doc['method']}",
                f"umpc.{doc['kind']}.{doc['spec_name']}", CASES[doc["kind"]](doc), seconds,
                doc["created"], props)


def failure_xml(command: str, spec: str, check: str, message: str) -> bytes:
    """JUnit XML of a command that ended with a negative answer before writing its
    artifact (exit 1: a failed assumption, an infeasible initial state): one failed case."""
    return _xml(f"umpc {command}: {spec}", f"umpc.{command}.{spec}",
                [Case(check, False, message.splitlines()[0] if message else check, message)],
                0.0, None, {})


def _xml(suite_name: str, classname: str, cases: list[Case], seconds: float,
         timestamp: str | None, props: dict[str, str]) -> bytes:
    failures = sum(not c.ok for c in cases)
    root = ET.Element("testsuites", name="umpc", tests=str(len(cases)),
                      failures=str(failures), errors="0", time=f"{seconds:.3f}")
    suite = ET.SubElement(root, "testsuite", name=suite_name, tests=str(len(cases)),
                          failures=str(failures), errors="0", skipped="0",
                          time=f"{seconds:.3f}", **({"timestamp": timestamp} if timestamp
                                                     else {}))
    if props:
        el = ET.SubElement(suite, "properties")
        for key, value in props.items():
            ET.SubElement(el, "property", name=key, value=value)
    for c in cases:
        tc = ET.SubElement(suite, "testcase", name=c.name, classname=classname, time="0")
        if not c.ok:
            fail = ET.SubElement(tc, "failure", message=c.message or "check failed",
                                 type="AssertionError")
            fail.text = "\n".join(t for t in dict.fromkeys((c.message, c.detail)) if t)
        elif c.message or c.detail:
            ET.SubElement(tc, "system-out").text = "\n".join(t for t in (c.message, c.detail)
                                                             if t)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_junit(path: Any, doc: dict[str, Any]) -> None:  # noqa: ANN401 - str or Path
    """Write the JUnit XML of ``doc`` to ``path`` (atomically; parent folders created)."""
    seconds = float((doc.get("timings_s") or {}).get("total", 0.0))
    _write(path, junit_xml(doc, seconds))


def write_failure(path: Any, command: str, spec: Any, exc: Any) -> None:  # noqa: ANN401
    """Write :func:`failure_xml` for a negative answer ``exc`` (a NegativeResultError)."""
    from pathlib import Path

    check = getattr(exc, "check", None) or type(exc).__name__
    _write(path, failure_xml(command, Path(spec).stem, check, exc.message))


def _write(path: Any, data: bytes) -> None:  # noqa: ANN401
    from pathlib import Path

    from umpc_cli.artifacts.atomic import atomic_write_bytes

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, data)
