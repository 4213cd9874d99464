"""Start-up stays light and ``--help`` teaches: what each option does and its default.

Start-up *time* is a benchmark (``benchmarks/startup.py``); here we check what it depends
on: which modules a command imports, in a fresh interpreter.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from umpc_cli.core.synthesis.methods import method_names

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
HEAVY = ("scipy.stats", "matplotlib", "highspy", "proxsuite", "jinja2")


def imported_by(*argv: str) -> set[str]:
    """The modules ``umpc ARGV`` has imported when it returns, in a fresh interpreter."""
    code = ("import sys, json\nfrom umpc_cli.cli.app import main\n"
            f"main({list(argv)!r})\n"
            "sys.stderr.write('\\nMODULES' + json.dumps(sorted(sys.modules)))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert "MODULES" in res.stderr, res.stderr
    return set(json.loads(res.stderr.rsplit("MODULES", 1)[1]))


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["design", "--help"]])
def test_version_and_help_import_no_numerics(argv: list[str]) -> None:
    mods = imported_by(*argv)
    loaded = [m for m in HEAVY + ("numpy", "scipy") if m in mods]
    assert loaded == [], f"umpc {' '.join(argv)} imported {loaded}"


def test_validate_imports_no_scipy() -> None:
    mods = imported_by("validate", str(EX31), "--quiet")
    assert "umpc_cli.spec" in mods  # it did validate
    loaded = sorted(m for m in mods if m.split(".")[0] in {"scipy", *HEAVY})
    assert loaded == []


def help_text(*argv: str) -> str:
    env = {**os.environ, "COLUMNS": "200", "TERM": "dumb", "NO_COLOR": "1"}
    res = subprocess.run([sys.executable, "-m", "umpc_cli", *argv, "--help"],
                         capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return res.stdout


@pytest.mark.parametrize("command", ["design", "simulate", "compare", "verify-mwps"])
def test_help_shows_defaults_and_no_placeholders(command: str) -> None:
    text = help_text(command)
    assert "[default: ./umpc-out/<spec name>/]" in text  # not eaten as rich markup
    assert "Output folder ." not in text
    for flag in ("--json", "--quiet", "--debug"):
        line = next(ln for ln in text.splitlines() if flag in ln)
        assert "<bool>" not in line, line


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_runs_steps_seed_are_described_with_defaults(command: str) -> None:
    lines = help_text(command).splitlines()
    for opt, default in (("--runs", "simulation.runs"), ("--steps", "simulation.steps"),
                         ("--seed", "simulation.seed")):
        i = next(i for i, ln in enumerate(lines) if opt in ln)
        block = " ".join(ln.strip(" │") for ln in lines[i:i + 3])
        assert f"[default: {default}" in block, block


def test_method_lists_every_registered_method() -> None:
    from umpc_cli.core.synthesis.registry import registered_methods

    text = " ".join(help_text("design").split())
    for name in registered_methods():
        assert name in text
    assert method_names() == registered_methods()


def test_shell_completion_is_offered_and_completes_methods() -> None:
    assert "--install-completion" in help_text()
    env = {**os.environ, "_UMPC_COMPLETE": "complete_bash",
           "COMP_WORDS": "umpc design --method tube-r", "COMP_CWORD": "3"}
    res = subprocess.run([sys.executable, "-c", "from umpc_cli.cli.app import main; main()"],
                         capture_output=True, text=True, timeout=120, env=env, cwd=ROOT)
    assert res.stdout.split() == ["tube-rigid"], res.stdout + res.stderr


def test_schema_help_lists_every_artifact_kind() -> None:
    from umpc_cli.report.schemas import SCHEMA_NAMES

    text = " ".join(help_text("schema").split())
    missing = [k for k in SCHEMA_NAMES if k not in text]
    assert missing == [], missing


def test_design_of_a_tube_spec_imports_only_its_method(tmp_path: Path) -> None:
    """``design`` imports the method its spec names: no scipy.stats, no other method."""
    mods = imported_by("design", str(EX31), "-o", str(tmp_path), "--quiet")
    assert (tmp_path / "design.json").is_file()  # it did design
    assert "umpc_cli.core.synthesis.methods.tube_tvcs" in mods
    others = sorted(m for m in mods if m.startswith(("umpc_cli.core.synthesis.methods.",
                                                     "umpc_cli.core.controllers.methods."))
                    and not m.endswith(".tube_tvcs"))
    assert others == [], f"design of a tube-tvcs spec imported {others}"
    heavy = ("scipy.stats", "umpc_cli.core.synthesis.scenario", "umpc_cli.core.synthesis.mwcc_dp")
    loaded = sorted(m for m in mods if m.startswith(heavy))
    assert loaded == [], f"design of a tube-tvcs spec imported {loaded}"


@pytest.mark.parametrize("name", method_names())
def test_the_first_lookup_of_a_method_imports_its_module(name: str) -> None:
    """The name → module rule of the lazy registries, in a fresh interpreter: looking up
    ``tube-tvcs`` imports ``methods.tube_tvcs`` of both layers, and every method registered
    then is registered by the module of its own name."""
    code = ("import json\n"
            "from umpc_cli.core.synthesis.registry import _DESIGNS, design_function, load_method\n"
            "from umpc_cli.core.controllers.base import _CONTROLLERS, _METHODS_PACKAGE\n"
            f"design_function({name!r})\n"
            f"load_method(_METHODS_PACKAGE, {name!r})\n"
            "print(json.dumps([{n: f.__module__ for n, f in _DESIGNS.items()},\n"
            "                  {n: f.__module__ for n, f in _CONTROLLERS.items()}]))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    designs, controllers = json.loads(res.stdout.splitlines()[-1])
    mod = name.replace("-", "_")
    assert designs[name] == f"umpc_cli.core.synthesis.methods.{mod}"
    assert controllers[name] == f"umpc_cli.core.controllers.methods.{mod}"
    for layer, table in (("synthesis", designs), ("controllers", controllers)):
        for n, module in table.items():
            assert module == f"umpc_cli.core.{layer}.methods.{n.replace('-', '_')}", (n, module)
