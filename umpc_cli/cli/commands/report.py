"""Placeholder registration; implemented in its own module."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    return None
