"""``umpc design SPEC``: offline synthesis and every assumption check → design.json."""

from __future__ import annotations

import typer

from umpc_cli.cli.commands.options import DebugOpt, JsonOpt, MethodOpt, OutOpt, QuietOpt, SpecArg
from umpc_cli.cli.console import Output, table


def register(app: typer.Typer) -> None:
    @app.command("design")
    def design(spec: SpecArg, out: OutOpt = None, method: MethodOpt = None,
               json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False) -> None:
        """Offline design: gains, invariant sets, tightenings, assumption checks."""
        from umpc_cli.cli.pipeline import run_design

        o = Output(json, quiet)
        run = run_design(spec, out, method)
        d = run.design
        o.print(table(f"{run.problem.name} · {d.method}: checks", ["", "check", "value", "detail"],
                      [["[green]✓[/green]" if c.ok else "[red]✗[/red]", c.name,
                        "" if c.value is None else f"{c.value:.6g}", c.detail] for c in d.checks]))
        o.print(table("sets", ["set", "inequalities", "dimension"],
                      [[k, S.n_facets, S.dim] for k, S in d.sets.items()]))
        o.print(table("online problem (thesis Table 3.2)",
                      ["variables", "equalities", "inequalities"],
                      [[d.qp_size.get("variables"), d.qp_size.get("equalities"),
                        d.qp_size.get("inequalities")]]))
        o.print(table("timings", ["step", "ms"],
                      [[k, f"{1e3 * v:.2f}"] for k, v in d.timings_s.items()]))
        o.print(f"wrote [bold]{run.path}[/bold]")
        o.result(run.document)
