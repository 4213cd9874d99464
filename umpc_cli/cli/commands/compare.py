"""``umpc compare SPEC --methods M1,M2,...``: one problem, several methods, same samples."""

from __future__ import annotations

from typing import Annotated

import typer

from umpc import method_names
from umpc_cli.cli.commands.options import (
    DebugOpt,
    JsonOpt,
    OutOpt,
    QuietOpt,
    RedesignOpt,
    ReferenceOpt,
    RunsOpt,
    SchedulerOpt,
    SeedOpt,
    SpecArg,
    StepsOpt,
    TimeLimitOpt,
    WorkersOpt,
)
from umpc_cli.cli.console import Output, render_verdict, table
from umpc_cli.cli.progress import stage_lines
from umpc_cli.errors import BadInputError


def _floats(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        raise BadInputError(f"--x0: expected comma-separated numbers, got {text!r}") from None


def register(app: typer.Typer) -> None:
    @app.command("compare")
    def compare(
        spec: SpecArg,
        methods: Annotated[str, typer.Option(
            "--methods", metavar="M1,M2,...", autocompletion=lambda: method_names(),
            help="Comma-separated methods, of: " + ", ".join(method_names()) + ".")],
        out: OutOpt = None,
        runs: RunsOpt = None, steps: StepsOpt = None, seed: SeedOpt = None,
        x0: Annotated[str | None, typer.Option(
            "--x0", metavar="X0", help="Common initial state, e.g. '48,-7' "
            "\\[default: simulation.x0 of the spec].")] = None,
        reference: ReferenceOpt = None,
        workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
        time_limit: TimeLimitOpt = None, redesign: RedesignOpt = False,
    ) -> None:
        """Effective domains, averaged value function per step, QP sizes and timings."""
        import umpc

        o = Output(json, quiet)
        names = [m for m in methods.replace(" ", "").split(",") if m]
        if not names:
            raise BadInputError("--methods: give at least one method")
        start = _floats(x0)
        with stage_lines(o) as on_stage:
            run = umpc.compare(spec, names, runs, steps, seed, x0=start,
                               out=out if out is not None else True, workers=workers,
                               scheduler=scheduler, time_limit=time_limit, on_stage=on_stage,
                               progress=o.progress, notice=o.print, redesign=redesign,
                               reference=reference)
        rows, notes = [], []
        for name, e in run.methods.items():
            dom = e.get("domain") or {}
            mc = e.get("mean_cost_per_step")
            total = sum(v for v in mc if v is not None) if mc else None
            ell = (e.get("closed_loop_cost") or {}).get("mean")
            st = e.get("solve_time_s") or {}
            rows.append([name, f"{dom['area']:.3f}" if dom.get("area") is not None else "—",
                         "—" if ell is None else f"{ell:.6g}",
                         "—" if total is None else f"{total:.6g}",
                         (e.get("qp_size") or {}).get("variables", "—"),
                         (e.get("qp_size") or {}).get("inequalities", "—"),
                         f"{1e6 * st['median']:.1f}" if st else "—"])
            if e.get("note"):
                notes.append(f"{name}: {e['note']}")
        o.print(table(f"{run.document['spec_name']}: comparison", [
            "method", "area of C_N", "common cost Σ ℓ", "own value Σ V",
            "QP vars", "QP ineqs", "median solve [µs]"], rows))
        o.print("common cost: mean over runs of Σ_k ℓ(x_k, u_k) with the spec's "
                "ℓ = xᵀQx + uᵀRu (with a reference: from the target, (x−x_s)ᵀQ(x−x_s) + "
                "(u−u_s)ᵀR(u−u_s)), the same for every method (compare methods by it). "
                "Own value: Σ_k of the mean of each method's optimal value V(x_k), whose cost "
                "definitions differ (terminal weights, tube or nominal states).")
        for line in notes:
            o.print(f"note — {line}")
        o.print(f"wrote [bold]{run.path}[/bold]")
        o.result(run.document)
        render_verdict(o, run.verdict)  # exit 1 if a method was refused or failed
