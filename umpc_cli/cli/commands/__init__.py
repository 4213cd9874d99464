"""One module per command; each defines ``register(app)``."""

from __future__ import annotations

import typer


def register_all(app: typer.Typer) -> None:
    """Attach every command to the app."""
    from umpc_cli.cli.commands import (
        compare,
        design,
        export,
        report,
        schema,
        simulate,
        validate,
        verify_mwps,
    )

    for mod in (validate, schema, design, simulate, compare, verify_mwps, report, export):
        mod.register(app)
