"""Architecture rules, checked on the source by AST (no import side effects):

* imports point downward (docs/architecture.md): ``cli`` → ``umpc`` (the public API) →
  ``pipeline`` → ``distributed`` → ``spec`` | ``report`` → ``artifacts`` → ``core`` →
  ``errors``; in particular ``core`` → only ``core`` and ``errors``; ``spec`` → no ``cli``,
  ``report``, ``artifacts``; ``distributed`` (where chunks run) → only ``core``,
  ``artifacts``, ``errors`` and itself; only ``cli`` and ``__main__`` import ``cli``; only
  ``cli`` may import ``umpc``, and ``umpc`` imports no ``cli`` (the library never needs the
  command line). ``lint-imports`` (pyproject.toml, in CI) checks the full contracts, with
  indirect imports; these tests keep the main rules in the suite;
* the core is pure: no ``print``, no ``open``, no global numpy RNG;
* every method has both a design function and a controller, and the spec knows it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "umpc_cli"
API = PKG.parent / "umpc"


def modules(sub: str = "", root: Path = PKG) -> list[Path]:
    return sorted(p for p in (root / sub).rglob("*.py") if "__pycache__" not in p.parts)


def module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported(path: Path, prefix: str = "umpc_cli") -> list[tuple[int, str]]:
    """Absolute names of the ``prefix`` modules a file imports (relative ones resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1])
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            out.append((node.lineno, name))
            # `from umpc_cli import cli` imports the subpackage
            out += [(node.lineno, f"{name}.{a.name}") for a in node.names if name == prefix]
    return [(line, n) for line, n in out if n == prefix or n.startswith(prefix + ".")]


def violations(sub: str, allowed: tuple[str, ...] | None = None,
               forbidden: tuple[str, ...] = ()) -> list[str]:
    bad = []
    for path in modules(sub):
        for line, name in imported(path):
            if allowed is not None and not any(name == a or name.startswith(a + ".")
                                               for a in allowed):
                bad.append(f"{path.relative_to(PKG.parent)}:{line} imports {name}")
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(PKG.parent)}:{line} imports {name}")
    return bad


def test_the_checker_sees_imports() -> None:
    """Guard against a checker that finds nothing (it would pass vacuously)."""
    names = {n for p in modules("core") for _, n in imported(p)}
    assert "umpc_cli.core.sets.polytope" in names and "umpc_cli.errors" in names
    rel = {n for _, n in imported(PKG / "core" / "sets" / "__init__.py")}
    assert all(n.startswith("umpc_cli.") for n in rel)


def test_the_api_sits_between_the_cli_and_the_pipeline() -> None:
    """``umpc`` (the public API) imports the library below it and never the command line;
    in ``umpc_cli`` only the command line imports ``umpc``."""
    used = {n for p in modules(root=API) for _, n in imported(p)}
    assert "umpc_cli.core.synthesis.registry" in used  # the checker sees the API's imports
    assert "umpc_cli.pipeline.stages" in used  # …and reaches the pipeline
    assert [n for n in used if n == "umpc_cli.cli" or n.startswith("umpc_cli.cli.")] == []
    bad = [f"{p.relative_to(PKG.parent)}:{line} imports {n}"
           for p in modules() for line, n in imported(p, "umpc")
           if p.relative_to(PKG).parts[0] != "cli"]
    assert bad == []
    seen = {n for _, n in imported(API / "__init__.py", "umpc")}
    assert {"umpc.sets", "umpc._design"} <= seen  # the detector sees imports of umpc


def test_commands_call_the_api_not_the_pipeline() -> None:
    """Each command is one ``umpc.*`` call and the rendering of its result: ``cli/`` imports
    no pipeline, chunks or core (the ``cli-over-api`` contract, with indirect imports)."""
    assert violations("cli", forbidden=("umpc_cli.pipeline", "umpc_cli.distributed",
                                        "umpc_cli.core")) == []
    calls = {n for p in modules("cli/commands") for _, n in imported(p, "umpc")}
    assert "umpc" in calls  # the detector sees the commands' imports of umpc


def test_pipeline_imports_no_cli_and_no_api() -> None:
    assert modules("pipeline"), "the pipeline layer is missing"
    assert violations("pipeline", forbidden=("umpc_cli.cli",)) == []
    bad = [f"{p.relative_to(PKG.parent)}:{line} imports {n}"
           for p in modules("pipeline") for line, n in imported(p, "umpc")]
    assert bad == []


def test_core_imports_only_core_and_errors() -> None:
    assert violations("core", allowed=("umpc_cli.core", "umpc_cli.errors")) == []


def test_spec_imports_no_outer_layer() -> None:
    assert violations("spec", forbidden=("umpc_cli.cli", "umpc_cli.report",
                                         "umpc_cli.artifacts")) == []


@pytest.mark.parametrize("layer", ["artifacts", "report"])
def test_artifacts_and_report_import_no_cli(layer: str) -> None:
    assert violations(layer, forbidden=("umpc_cli.cli", "umpc_cli.pipeline",
                                        "umpc_cli.distributed")) == []


def test_distributed_imports_only_core_artifacts_and_errors() -> None:
    assert violations("distributed", allowed=(
        "umpc_cli.core", "umpc_cli.artifacts", "umpc_cli.errors", "umpc_cli.distributed",
        "umpc_cli"), forbidden=("umpc_cli.cli", "umpc_cli.spec", "umpc_cli.report",
                                "umpc_cli.pipeline")) == []
    assert modules("distributed"), "the distributed layer is missing"


def test_only_cli_and_main_import_cli() -> None:
    bad = []
    for path in modules():
        rel = path.relative_to(PKG)
        if rel.parts[0] == "cli" or rel == Path("__main__.py"):
            continue
        bad += [f"{rel}:{line} imports {n}" for line, n in imported(path)
                if n == "umpc_cli.cli" or n.startswith("umpc_cli.cli.")]
    assert bad == []


GLOBAL_RNG = {"seed", "rand", "randn", "randint", "random", "random_sample", "choice",
              "shuffle", "permutation", "normal", "uniform", "standard_normal", "ranf",
              "sample", "random_integers", "multivariate_normal", "binomial", "poisson"}


def impure_calls(text: str, where: str) -> list[str]:
    """``print(…)``, ``open(…)``, ``Path.read_text``-style file I/O and
    ``np.random.<f>(…)`` / ``numpy.random.<f>(…)`` with a global-state function f
    (``np.random.default_rng`` and ``Generator`` methods are fine)."""
    tree = ast.parse(text, filename=where)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "numpy.random":
            bad += [f"{where}:{node.lineno} imports numpy.random.{a.name}"
                    for a in node.names if a.name in GLOBAL_RNG]
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Name) and f.id in ("print", "open"):
            bad.append(f"{where}:{node.lineno} calls {f.id}()")
        if (isinstance(f, ast.Attribute) and f.attr in GLOBAL_RNG
                and isinstance(f.value, ast.Attribute) and f.value.attr == "random"
                and isinstance(f.value.value, ast.Name) and f.value.value.id in ("np", "numpy")):
            bad.append(f"{where}:{node.lineno} calls np.random.{f.attr}()")
        if isinstance(f, ast.Attribute) and f.attr in ("write_text", "write_bytes",
                                                        "read_text", "read_bytes"):
            bad.append(f"{where}:{node.lineno} calls .{f.attr}()")
    return bad


def test_impure_call_detector_works() -> None:
    probe = ("import numpy as np\nfrom numpy.random import seed\nprint(1)\nopen('x')\n"
             "np.random.seed(0)\nnp.random.rand(3)\nnp.random.default_rng(0).normal()\n")
    found = impure_calls(probe, "probe.py")
    assert sorted(b.split(" ", 1)[1] for b in found) == sorted([
        "imports numpy.random.seed", "calls print()", "calls open()", "calls np.random.seed()",
        "calls np.random.rand()"])


def test_core_is_pure() -> None:
    bad = [b for p in modules("core")
           for b in impure_calls(p.read_text(encoding="utf-8"), str(p.relative_to(PKG.parent)))]
    assert bad == []


def test_registries_are_complete() -> None:
    from umpc_cli.core.controllers.base import registered_controllers
    from umpc_cli.core.synthesis.methods import method_names
    from umpc_cli.core.synthesis.registry import registered_methods
    from umpc_cli.spec.models import METHODS

    designs, controllers = registered_methods(), registered_controllers()
    assert designs == controllers
    assert method_names() == designs  # what --help and completion list, without importing
    assert set(designs) <= set(METHODS)
    missing = sorted(set(METHODS) - set(designs))
    assert missing == [], f"spec methods without an implementation: {missing}"
