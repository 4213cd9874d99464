"""``umpc design SPEC``: offline synthesis and every assumption check → design.json."""

from __future__ import annotations

import typer

from umpc_cli.cli.commands.options import (
    DebugOpt,
    JsonOpt,
    JunitOpt,
    MethodOpt,
    OutOpt,
    QuietOpt,
    SpecArg,
    TimeLimitOpt,
)
from umpc_cli.cli.console import Output, junit_on_failure, table
from umpc_cli.cli.progress import stage_lines


def _matrix(M) -> str:  # noqa: ANN001 - a numpy array
    """A gain as rows of 6 significant digits: ``[[-0.6, -1.2]]``."""
    rows = [", ".join(f"{float(v):.6g}" for v in row) for row in M.reshape(M.shape[0], -1)]
    return "[" + ", ".join(f"[{r}]" for r in rows) + "]"


def _same(A, B) -> bool:  # noqa: ANN001
    return A.shape == B.shape and bool((A == B).all())


def register(app: typer.Typer) -> None:
    @app.command("design")
    def design(spec: SpecArg, out: OutOpt = None, method: MethodOpt = None,
               json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
               time_limit: TimeLimitOpt = None, junit: JunitOpt = None) -> None:
        """Offline design: gains, invariant sets, tightenings, assumption checks."""
        import umpc

        o = Output(json, quiet)
        with stage_lines(o) as on_stage, junit_on_failure(junit, "design", spec):
            run = umpc.design(spec, method, out=out if out is not None else True,
                              time_limit=time_limit, on_stage=on_stage)
        d, p = run.core, run.core.problem
        o.print(table(f"{p.name} · {d.method}: checks", ["", "check", "value", "detail"],
                      [["[green]✓[/green]" if c.ok else "[red]✗[/red]", c.name,
                        "" if c.value is None else f"{c.value:.6g}", c.detail] for c in d.checks]))
        if d.K is not None:
            o.print(f"K = {_matrix(d.K)}")
            o.print(f"    (rows: inputs {', '.join(p.input_names)}; "
                    f"columns: states {', '.join(p.state_names)})")
        if d.K_f is not None and not (d.K is not None and _same(d.K_f, d.K)):
            o.print(f"K_f = {_matrix(d.K_f)}")
        chance = d.info.get("chance")
        if chance:
            o.print("constraints: " + "; ".join(
                f"{g} " + ("hard" if v["kind"] == "hard" else f"chance, risk {v['risk']:g}")
                + f" ({'spec' if v['source'] == 'spec' else 'default'})"
                for g, v in chance.items()))
        o.print(table("sets", ["set", "inequalities", "dimension"],
                      [[k, S.n_facets, S.dim] for k, S in d.sets.items()]))
        o.print(table("online problem (thesis Table 3.2)",
                      ["variables", "equalities", "inequalities"],
                      [[d.qp_size.get("variables"), d.qp_size.get("equalities"),
                        d.qp_size.get("inequalities")]]))
        o.print(table("timings", ["step", "ms"],
                      [[k, f"{1e3 * v:.2f}"] for k, v in d.timings_s.items()]))
        o.print(f"wrote [bold]{run.path}[/bold]")
        if junit is not None:
            from umpc_cli.report.junit import write_junit

            write_junit(junit, run.to_dict())
        # a ✗ is a negative answer: exit 1 after design.json is written, and with --json the
        # error is then the one document on stdout
        run.require_ok()
        o.result(run.to_dict())
