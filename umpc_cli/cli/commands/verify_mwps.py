"""``umpc verify-mwps SPEC``: a statistical certificate of mission-wide safety."""

from __future__ import annotations

from typing import Annotated

import typer

from umpc_cli.cli.commands.options import (
    DebugOpt,
    JsonOpt,
    MethodOpt,
    OutOpt,
    QuietOpt,
    SeedOpt,
    SpecArg,
)
from umpc_cli.cli.console import Output, table


def register(app: typer.Typer) -> None:
    @app.command("verify-mwps")
    def verify_mwps(
        spec: SpecArg, out: OutOpt = None,
        missions: Annotated[str | None, typer.Option(
            "--missions", help="Number of missions, or 'auto' (enough to certify the "
            "threshold if the true rate equals a 1000-mission pilot estimate) "
            "\\[default: simulation.runs of the spec].")] = None,
        confidence: Annotated[float, typer.Option("--confidence", help="Confidence level.")] = 0.99,
        threshold: Annotated[float | None, typer.Option(
            "--threshold", help="MWPS to certify \\[default: the method's own guarantee].")] = None,
        length: Annotated[int | None, typer.Option(
            "--length", min=1, help="Mission length \\[default: controller.mission.length, "
            "else simulation.steps].")] = None,
        seed: SeedOpt = None,
        method: MethodOpt = None,
        policy: Annotated[str | None, typer.Option(
            "--policy", help="mwcc-dp: which policy to run (lp, lagrangian, unconstrained, "
            "mixture) \\[default: lp].")] = None,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
    ) -> None:
        """Estimate the mission-wide probability of safety and certify a lower bound.

        Exit 0 when the exact one-sided Clopper–Pearson lower bound is ≥ the threshold,
        1 when it is not.
        """
        from umpc_cli.cli.certify import run_certificate

        o = Output(json, quiet)
        run = run_certificate(spec, out, missions=missions, confidence=confidence,
                              threshold=threshold, seed=seed, method=method, length=length,
                              policy=policy, progress=o.progress)
        d = run.document
        o.print(table(f"{run.problem.name} · {run.design.method}: mission-wide safety",
                      ["quantity", "value"], [
            ["missions (length)", f"{d['missions']} ({d['mission_length']})"],
            ["successes", d["successes"]],
            ["estimate", f"{d['estimate']:.6f}"],
            [f"lower bound ({d['confidence']:.0%}, exact one-sided)", f"{d['lower_bound']:.6f}"],
            ["threshold", f"{d['threshold']:.6g} ({d['threshold_source']})"],
            ["stage-wise bound (7.8) needs per stage",
             f"{d['stagewise']['stagewise_level_needed']:.6f}"],
            ["smallest stage-wise probability", f"{d['stagewise']['min_stage_probability']:.6f}"],
            ["missions needed at this estimate", str(d["missions_needed"])],
        ]))
        verdict = "[green]certified[/green]" if d["certified"] else "[red]NOT certified[/red]"
        o.print(f"{verdict}: wrote [bold]{run.path}[/bold]")
        o.result(d)
        if not d["certified"]:
            raise typer.Exit(1)
