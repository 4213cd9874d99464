"""``umpc validate SPEC``: parse and validate a spec, print the normalized problem."""

from __future__ import annotations

import typer

from umpc_cli.cli.commands.options import DebugOpt, JsonOpt, MethodOpt, QuietOpt, SpecArg
from umpc_cli.cli.console import Output, table


def register(app: typer.Typer) -> None:
    @app.command("validate")
    def validate(spec: SpecArg, method: MethodOpt = None, json: JsonOpt = False,
                 quiet: QuietOpt = False, debug: DebugOpt = False) -> None:
        """Parse and validate SPEC; print the normalized problem. Writes nothing."""
        from umpc_cli.spec import load_problem, problem_summary

        out = Output(json, quiet)
        problem = load_problem(spec, method=method)
        rows = problem_summary(problem)
        from rich.markup import escape  # units such as "[m/s]" are not markup

        out.print(table(f"{problem.name}: valid spec", ["field", "value"],
                        [[k, escape(v)] for k, v in rows]))
        out.result({"valid": True, "spec_name": problem.name, "spec_sha256": problem.spec_sha256,
                    "method": problem.method, "summary": dict(rows)})
