"""``umpc schema``: the JSON Schema of the spec (for editors and CI linting)."""

from __future__ import annotations

import json as _json
import sys
from typing import Annotated

import typer

from umpc_cli.cli.commands.options import DebugOpt, JsonOpt, QuietOpt
from umpc_cli.errors import BadInputError


def register(app: typer.Typer) -> None:
    @app.command("schema")
    def schema(
        artifact: Annotated[str | None, typer.Option(
            "--artifact", metavar="KIND",
            help="Print the schema of an artifact instead: design, simulation, comparison, "
            "certificate, controller (umpc export), or trajectories (the arrays of "
            "trajectories.npz).")] = None,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
    ) -> None:
        """Print the JSON Schema of the spec (or of an artifact) on stdout."""
        if artifact is None:
            from umpc_cli.spec import spec_json_schema

            doc = spec_json_schema()
        else:
            from umpc_cli.report import schemas

            try:
                doc = schemas.artifact_schema(artifact)
            except KeyError:
                raise BadInputError(f"--artifact: unknown kind {artifact!r}; choose one of "
                                    f"{', '.join(schemas.SCHEMA_NAMES)}") from None
        sys.stdout.write(_json.dumps(doc, indent=2) + "\n")
