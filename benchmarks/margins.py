"""Certified margins of every strictly certified set in every shipped config, and the ε′ of
every mwcc-dp config with its cost at ε′ and at ε and the verdict of `umpc verify-mwps`.

Runs the real commands (`umpc design CONFIG -o DIR --quiet [--method M]`, and for mwcc-dp
`umpc verify-mwps CONFIG -o DIR --json` at its default threshold and missions) and prints
two Markdown tables from `design.json` (`sets_info`, `dp`) and `certificate.json`.

    python benchmarks/margins.py [--out DIR] [--only SUBSTRING] [--no-verify]

Not a timing benchmark: it runs on a loaded machine too (a few minutes, mostly mwcc-dp).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs" / "thesis").glob("*.yaml")) + sorted(
    (ROOT / "configs" / "examples").glob("*.yaml"))
EXTRA_METHODS = {  # configs the README / tests design with several methods
    "ch3_ex1_double_integrator": ["tube-chisci", "tube-rigid", "tube-mayne-langson"],
    "cart3": ["tube-rigid"],
    "cart3_force": ["tube-rigid"],
    "two_mass_spring": ["tube-rigid"],
}
FIELDS = ("facets", "certified_margin", "containment_margin", "epsilon_achieved")


def spec_method(path: Path) -> str:
    for line in path.read_text(encoding="utf-8").splitlines():
        s = line.strip()
        if s.startswith("method:"):
            return s.split(":", 1)[1].split("#")[0].strip()
    return "?"


def umpc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "umpc_cli", *args], capture_output=True,
                          text=True, check=False)


def fmt(v: object) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: a temp dir)")
    ap.add_argument("--only", default="", help="only configs whose name contains this")
    ap.add_argument("--no-verify", action="store_true", help="skip verify-mwps on mwcc-dp")
    a = ap.parse_args()
    out = a.out or Path(tempfile.mkdtemp(prefix="umpc-margins-"))
    sets_rows, dp_rows = [], []
    for cfg in CONFIGS:
        if a.only not in cfg.stem:
            continue
        base = spec_method(cfg)
        for method in [base, *EXTRA_METHODS.get(cfg.stem, [])]:
            d = out / f"{cfg.stem}-{method}"
            args = ["design", str(cfg), "-o", str(d), "--quiet"]
            if method != base:
                args += ["--method", method]
            r = umpc(*args)
            doc_path = d / "design.json"
            if not doc_path.exists():
                msg = (r.stderr.strip().splitlines() or ["?"])[-1][:80]
                sets_rows.append((cfg.stem, method, "–", {}, f"exit {r.returncode}: {msg}"))
                continue
            doc = json.loads(doc_path.read_text(encoding="utf-8"))
            for name, info in (doc.get("sets_info") or {}).items():
                sets_rows.append((cfg.stem, method, name, info, f"exit {r.returncode}"))
            if not doc.get("sets_info"):
                sets_rows.append((cfg.stem, method, "(none)", {}, f"exit {r.returncode}"))
            if method == "mwcc-dp":
                dp = doc["dp"]
                row = {"config": cfg.stem, "eps": dp["risk"], "eps_d": dp["design_risk"],
                       "cost_d": dp["policies"]["lp"]["cost"], "cost": dp["at_risk"]["cost"],
                       "mwps_grid": dp["policies"]["lp"]["mwps"],
                       "mwps_refined": (dp.get("refined") or {}).get("lp"),
                       "mc_lower": dp["margin"]["monte_carlo"]["lower_bound"],
                       "design_exit": r.returncode}
                if not a.no_verify:
                    v = umpc("verify-mwps", str(cfg), "-o", str(d), "--json")
                    try:
                        cert = json.loads(v.stdout)
                    except json.JSONDecodeError:
                        cert = {}
                    row |= {"verify_exit": v.returncode, "decision": cert.get("decision"),
                            "missions": cert.get("missions"), "lower": cert.get("lower_bound"),
                            "threshold": cert.get("threshold")}
                dp_rows.append(row)
    print("| config | method | set | facets | certified margin | containment margin "
          "| ε achieved | design |")
    print("|---|---|---|---|---|---|---|---|")
    for cfg, method, name, info, status in sets_rows:
        print(f"| {cfg} | {method} | {name} | "
              + " | ".join(fmt(info.get(k)) for k in FIELDS) + f" | {status} |")
    if dp_rows:
        print()
        print("| config | ε | ε′ | cost at ε′ | cost at ε | MWPS grid / ×r grid / MC lower "
              "| verify-mwps (threshold, missions): decision, lower bound, exit |")
        print("|---|---|---|---|---|---|---|")
        for r in dp_rows:
            v = (f"{fmt(r.get('threshold'))}, {r.get('missions')}: {r.get('decision')}, "
                 f"{fmt(r.get('lower'))}, exit {r.get('verify_exit')}"
                 if "verify_exit" in r else "not run")
            print(f"| {r['config']} | {r['eps']:g} | {r['eps_d']:.6g} | {r['cost_d']:.6g} | "
                  f"{r['cost']:.6g} | {r['mwps_grid']:.6g} / {fmt(r['mwps_refined'])} / "
                  f"{r['mc_lower']:.6g} | {v} |")
    print(f"\n(artifacts in {out})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
