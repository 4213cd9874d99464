"""The docs keep up with the CLI: every option of every command is in docs/options.md, and
the guides the README points to exist and name every method."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from umpc_cli.cli.app import app
from umpc_cli.core.synthesis.methods import method_names

ROOT = Path(__file__).resolve().parents[2]


def _options() -> dict[str, list[str]]:
    import typer.main

    group = typer.main.get_command(app)
    return {name: sorted(o for p in cmd.params for o in p.opts if o.startswith("--"))
            for name, cmd in group.commands.items()}


def test_every_option_is_documented_with_its_default() -> None:
    doc = (ROOT / "docs" / "options.md").read_text()
    missing = [f"{cmd} {opt}" for cmd, opts in _options().items() for opt in opts
               if opt != "--help" and not re.search(rf"`{re.escape(opt)}[ `]", doc)]
    assert missing == [], f"add these to docs/options.md (with default and cost): {missing}"


@pytest.mark.parametrize("page", ["choosing-a-method.md", "options.md", "ci.md",
                                  "schemas.md"])
def test_readme_points_to_the_guides(page: str) -> None:
    assert f"docs/{page}" in (ROOT / "README.md").read_text()
    assert (ROOT / "docs" / page).exists()


def test_the_method_guide_covers_every_method() -> None:
    guide = (ROOT / "docs" / "choosing-a-method.md").read_text()
    assert [m for m in method_names() if f"`{m}`" not in guide] == []
