"""Options shared by the commands."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

SpecArg = Annotated[Path, typer.Argument(help="The problem spec (YAML, version 1).",
                                         show_default=False)]
OutOpt = Annotated[Path | None, typer.Option(
    "-o", "--out", help="Output folder [default: ./umpc-out/<spec name>/].")]
JsonOpt = Annotated[bool, typer.Option(
    "--json", help="Print the artifact summary as JSON on stdout, nothing else.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Show a traceback on errors.")]
MethodOpt = Annotated[str | None, typer.Option(
    "--method", "-m", help="Override controller.method.")]
