"""Rich consoles: diagnostics and tables on stderr, results (``--json``) on stdout."""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.text import Text


@dataclass
class Output:
    """Where a command writes: ``--json`` prints one JSON document on stdout and nothing
    else; ``--quiet`` silences everything but errors."""

    json: bool = False
    quiet: bool = False

    def __post_init__(self) -> None:
        self.err = Console(stderr=True, highlight=False, soft_wrap=True)

    @property
    def show(self) -> bool:
        return not (self.json or self.quiet)

    def print(self, *objs: Any) -> None:  # noqa: ANN401
        if self.show:
            self.err.print(*objs)

    def result(self, doc: dict[str, Any]) -> None:
        """The command's machine-readable summary (``--json``)."""
        if self.json:
            from umpc_cli.artifacts.atomic import dumps

            sys.stdout.write(dumps(doc))
            sys.stdout.flush()

    @contextmanager
    def progress(self, description: str, total: int):  # noqa: ANN201
        """A progress bar on stderr (off with --json/--quiet); yields ``advance(n)``, which
        also raises a received interrupt again (:func:`umpc_cli.cli.signals.check`)."""
        from umpc_cli.cli.signals import check

        if not self.show:
            yield lambda n=1: check()
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeRemainingColumn,
        )

        bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                       MofNCompleteColumn(), TimeRemainingColumn(), console=self.err,
                       transient=True)
        with bar:
            task = bar.add_task(description, total=total)

            def advance(n: int = 1) -> None:
                check()
                bar.advance(task, n)

            yield advance


def table(title: str, columns: list[str], rows: list[list[Any]]) -> Table:
    """A simple rich table."""
    t = Table(title=escape(title), title_justify="left", show_lines=False)
    first = max((Text.from_markup(str(r[0])).cell_len for r in rows), default=0)
    for i, c in enumerate(columns):  # the first column names the row: never cut it
        t.add_column(escape(c), no_wrap=i == 0, min_width=first if i == 0 else None)
    for r in rows:
        t.add_row(*[str(v) for v in r])
    return t


@contextmanager
def junit_on_failure(junit: Any, command: str, spec: Any):  # noqa: ANN401, ANN201
    """With ``--junit FILE``: a negative answer raised before the artifact was written
    (exit 1) still leaves a JUnit report, its one case failed with the message."""
    from umpc_cli.errors import NegativeResultError

    try:
        yield
    except NegativeResultError as exc:
        if junit is not None:
            from umpc_cli.report.junit import write_failure

            write_failure(junit, command, spec, exc)
        raise


def error_json(code: int, kind: str, message: str) -> None:
    """With ``--json``, failures still print one JSON object on stdout."""
    sys.stdout.write(json.dumps({"exit_code": code, "error": {"type": kind, "message": message}})
                     + "\n")


def render_verdict(o: Output, verdict: dict) -> None:
    """The command's verdict on the console (stderr), then exit 1 when it is negative:
    the exit code, the console and the artifacts say the same."""
    import typer

    for n in verdict.get("notes") or []:
        o.print(f"[yellow]note[/yellow] — {n['claim']}: {n['detail']}")
    if verdict["ok"]:
        o.print(f"[green]verdict: pass[/green] — every claim and assumption holds "
                f"({len(verdict.get('cases') or [])} checked)")
        return
    o.print("[red]verdict: fail[/red] — " + "; ".join(
        f"{r['claim']}: {r['detail']}" for r in verdict["reasons"]))
    raise typer.Exit(1)
