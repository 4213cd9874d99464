"""The package's import graph, counted per layer pair (docs/architecture.md).

Reads the source by AST (nothing is imported), resolves relative imports, counts every
import statement (module-level and the lazy ones inside functions) as one edge from the
importing module to the imported module, groups modules into the layers of
docs/architecture.md and prints the edges per (from-layer, to-layer) pair, marking the
pairs that point upward (against the layering) and listing those edges.

    python benchmarks/import_graph.py            # edges per layer pair, upward ones listed
    python benchmarks/import_graph.py --json     # the same as one JSON document

A module that does not exist yet (e.g. ``umpc_cli.pipeline`` before issue 22) just has no
edges; a module in no layer is reported as such.
"""

from __future__ import annotations

import argparse
import ast
import json
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("umpc", "umpc_cli")

# top to bottom; a module belongs to the layer with the longest prefix it starts with
# ("name=": that module only, not its submodules).
# Layers on one row (a tuple) are siblings: independent of each other's rank.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("cli", ("umpc_cli.cli", "umpc_cli.__main__")),
    ("api", ("umpc",)),
    ("pipeline", ("umpc_cli.pipeline",)),
    ("distributed", ("umpc_cli.distributed",)),
    ("spec", ("umpc_cli.spec",)),
    ("report", ("umpc_cli.report",)),
    ("artifacts", ("umpc_cli.artifacts",)),
    ("core.simulation", ("umpc_cli.core.simulation",)),
    ("core.controllers", ("umpc_cli.core.controllers",)),
    ("core.synthesis", ("umpc_cli.core.synthesis",)),
    ("core.verification", ("umpc_cli.core.verification",)),
    ("core.base", ("umpc_cli.core.problem", "umpc_cli.core.moments",
                   "umpc_cli.core.distributions", "umpc_cli.core.initial_state")),
    ("core.sets", ("umpc_cli.core.sets",)),
    ("core.solvers", ("umpc_cli.core.solvers",)),
    ("core.numerics", ("umpc_cli.core.linalg", "umpc_cli.core.tolerances",
                       "umpc_cli.core.seeding", "umpc_cli.core.budget", "umpc_cli.core.status",
                       "umpc_cli.core=")),
    ("errors", ("umpc_cli.errors",)),
    ("umpc_cli", ("umpc_cli=",)),  # the package root: __version__ only
]
# rank: lower = higher up. Siblings share a rank (no order between them).
RANK = {"cli": 0, "api": 1, "pipeline": 2, "distributed": 3, "spec": 4, "report": 4,
        "artifacts": 4, "core.simulation": 5, "core.controllers": 6, "core.synthesis": 7,
        "core.verification": 8, "core.base": 9, "core.solvers": 10, "core.sets": 11,
        "core.numerics": 12, "errors": 13, "umpc_cli": 14}
# within a rank, which sibling may import which (report reads spec and artifacts;
# spec reads files through artifacts.identity? no: only these are allowed)
SIBLING_OK = {("report", "artifacts"), ("spec", "artifacts")}


def layer_of(module: str) -> str | None:
    best = None
    for name, prefixes in LAYERS:
        for p in prefixes:
            exact = p.endswith("=")
            p = p.rstrip("=")
            hit = module == p or (not exact and module.startswith(p + "."))
            if hit and (best is None or len(p) > best[1]):
                best = (name, len(p))
    return best[0] if best else None


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def edges_of(path: Path) -> list[tuple[str, str, int]]:
    """(importer, imported, line) for every import of a project module in ``path``."""
    me = module_name(path)
    package = me.split(".") if path.name == "__init__.py" else me.split(".")[:-1]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            # `from pkg import sub` is an edge to the submodule, `from mod import f` to mod
            subs = [f"{mod}.{a.name}" for a in node.names if _is_module(f"{mod}.{a.name}")]
            names = subs + ([mod] if len(subs) < len(node.names) else [])
        for n in names:
            if n.split(".")[0] in PACKAGES:
                out.append((me, n, node.lineno))
    return out


def _is_module(name: str) -> bool:
    p = ROOT.joinpath(*name.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def all_edges() -> list[tuple[str, str, int]]:
    out = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            if "__pycache__" not in path.parts:
                out += edges_of(path)
    return out


def upward(src: str, dst: str) -> bool:
    if src == dst:
        return False
    rs, rd = RANK[src], RANK[dst]
    return rd < rs or (rd == rs and (src, dst) not in SIBLING_OK)


def summary() -> dict:
    edges = all_edges()
    pairs: Counter[tuple[str, str]] = Counter()
    up, unplaced = [], set()
    for a, b, line in edges:
        la, lb = layer_of(a), layer_of(b)
        if la is None or lb is None:
            unplaced.add(a if la is None else b)
            continue
        pairs[(la, lb)] += 1
        if upward(la, lb):
            up.append(f"{a}:{line} -> {b}  ({la} -> {lb})")
    return {"edges": len(edges),
            "pairs": {f"{a} -> {b}": n for (a, b), n in sorted(
                pairs.items(), key=lambda kv: (RANK[kv[0][0]], kv[0][0], RANK[kv[0][1]]))},
            "upward": up, "unplaced": sorted(unplaced)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    s = summary()
    if ap.parse_args().json:
        print(json.dumps(s, indent=1))
        return
    print(f"{s['edges']} import edges between project modules")
    for pair, n in s["pairs"].items():
        a, b = pair.split(" -> ")
        mark = "  UPWARD" if upward(a, b) else ""
        print(f"  {pair:42s} {n:4d}{mark}")
    print(f"{len(s['upward'])} upward edges")
    for e in s["upward"]:
        print("  " + e)
    if s["unplaced"]:
        print("in no layer:", ", ".join(s["unplaced"]))


if __name__ == "__main__":
    main()
