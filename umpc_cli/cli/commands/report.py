"""``umpc report DIR``: a self-contained HTML report of the artifacts in DIR."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from umpc_cli.cli.commands.options import DebugOpt, JsonOpt, QuietOpt
from umpc_cli.cli.console import Output

DirArg = Annotated[Path, typer.Argument(
    help="Output folder of umpc design/simulate/compare/verify-mwps.", show_default=False)]


def register(app: typer.Typer) -> None:
    @app.command("report")
    def report(folder: DirArg, json: JsonOpt = False, quiet: QuietOpt = False,
               debug: DebugOpt = False) -> None:
        """Write DIR/report.html: checks, sets, trajectories, violation rates, certificate.

        One file, figures inline (SVG), nothing loaded from the network.
        """
        from umpc_cli.report.html import build_report

        o = Output(json, quiet)
        t = time.perf_counter()
        res = build_report(folder)
        o.print(f"sections: {', '.join(res.sections)}")
        o.print(f"wrote [bold]{res.path}[/bold] in {time.perf_counter() - t:.2f} s")
        o.result({"report": str(res.path), "sections": res.sections})
