"""``umpc verify-mwps SPEC``: a statistical certificate of mission-wide safety."""

from __future__ import annotations

from typing import Annotated

import typer

from umpc_cli.cli.commands.options import (
    DebugOpt,
    JsonOpt,
    JunitOpt,
    MethodOpt,
    OutOpt,
    QuietOpt,
    RedesignOpt,
    ReferenceOpt,
    SchedulerOpt,
    SeedOpt,
    SpecArg,
    TimeLimitOpt,
    WorkersOpt,
)
from umpc_cli.cli.console import Output, junit_on_failure, render_verdict, table
from umpc_cli.cli.progress import stage_lines


def register(app: typer.Typer) -> None:
    @app.command("verify-mwps")
    def verify_mwps(
        spec: SpecArg, out: OutOpt = None,
        missions: Annotated[str | None, typer.Option(
            "--missions", help="Number of missions fixed in advance (exact one-sided "
            "Clopper–Pearson), or 'auto': an anytime-valid sequential certificate checked "
            "after every chunk, stopping once certified or refuted \\[default: "
            "simulation.runs].")] = None,
        max_missions: Annotated[int | None, typer.Option(
            "--max-missions", min=1, help="Budget of --missions auto; 'undecided' (exit 1) "
            "when spent \\[default: 1000000].")] = None,
        confidence: Annotated[float, typer.Option("--confidence", help="Confidence level.")] = 0.99,
        threshold: Annotated[float | None, typer.Option(
            "--threshold", help="MWPS to certify \\[default: the design's MWPS target: "
            "S = S0·Πγ_k for smpc-mwps, 1 − controller.mission.risk for mwcc-dp; required "
            "for other methods].")] = None,
        length: Annotated[int | None, typer.Option(
            "--length", min=1, help="Mission length \\[default: controller.mission.length, "
            "else simulation.steps].")] = None,
        seed: SeedOpt = None,
        method: MethodOpt = None,
        policy: Annotated[str | None, typer.Option(
            "--policy", help="mwcc-dp: which policy to run (lp, lagrangian, unconstrained, "
            "mixture) \\[default: lp].")] = None,
        reference: ReferenceOpt = None,
        workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
        time_limit: TimeLimitOpt = None, junit: JunitOpt = None, redesign: RedesignOpt = False,
    ) -> None:
        """Estimate the mission-wide probability of safety and certify a lower bound.

        Exit 0 when the lower bound is ≥ the threshold (certified), 1 when it is not
        (refuted: the upper bound is below it; undecided: neither). A fixed --missions N
        is exact one-sided Clopper–Pearson; --missions auto is a beta-binomial mixture
        confidence sequence, valid whenever it stops.
        """
        import umpc

        o = Output(json, quiet)
        with stage_lines(o) as on_stage, junit_on_failure(junit, "verify-mwps", spec):
            d = umpc.verify_mwps(spec, missions, confidence, threshold, length=length,
                                 seed=seed, max_missions=max_missions, method=method,
                                 policy=policy, out=out if out is not None else True,
                                 workers=workers, scheduler=scheduler, time_limit=time_limit,
                                 on_stage=on_stage, progress=o.progress, notice=o.print,
                                 redesign=redesign, reference=reference)
        law = d.design.core.problem.initial_state
        what = d["certifies"]
        rows = [
            ["procedure", d["procedure"]],
            ["missions (length)", f"{d['missions']} ({d['mission_length']})"],
            ["successes", d["successes"]],
            ["estimate", f"{d['estimate']:.6f}"],
            [f"bounds ({d['confidence']:.6g} each)",
             f"[{d['lower_bound']:.6f}, {d['upper_bound']:.6f}]"],
            ["threshold", f"{d['threshold']:.6g} ({d['threshold_source']})"],
            ["stage-wise bound (7.8) needs per stage",
             f"{d['stagewise']['stagewise_level_needed']:.6f}"],
            ["smallest stage-wise probability", f"{d['stagewise']['min_stage_probability']:.6f}"],
            ["certifies", f"{what['method']}, design seed {what['design_seed']}"
             + (f", pool seed {what['pool_seed']} ({what['pools']})" if "pool_seed" in what
                else "") + f", mission seed {what['mission_seed']}"],
            ["  initial state", str(what["x0"]) if law is None else law.describe()],
            ["  disturbance", str(what["disturbance"])],
        ]
        rows += [[f"  {f} sha256", h] for f, h in what["inputs_sha256"].items()]
        g = d.get("method_guarantee")
        if g:
            rows.append(["method's a-priori guarantee",
                         f"MWPS ≥ {g['mwps']:.6g} at confidence {g['confidence']:.10g}"
                         if g.get("confidence") is not None else
                         f"none (pools: {g.get('pools')}; S = {g['mwps']:.6g} is the target: "
                         "this certificate is the guarantee)"])
        o.print(table(f"{d['spec_name']} · {d.design.method}: mission-wide safety",
                      ["quantity", "value"], rows))
        verdict = {"certified": "[green]certified[/green]",
                   "refuted": "[red]refuted[/red] (upper bound < threshold)"}.get(
            d["decision"], "[yellow]undecided[/yellow] (lower bound < threshold ≤ upper "
            "bound): " + (
                "raise --max-missions (the sequence is valid whenever it stops, so "
                "continuing it is allowed)" if d["procedure"] != "clopper-pearson" else
                "use --missions auto, which may go on until it decides; a fixed-n rerun "
                "with more missions of this seed re-uses these missions and voids its bound"))
        o.print(f"{verdict}" + (f" for {law.describe()}" if law is not None else "")
                + f": wrote [bold]{d.path}[/bold]")
        o.result(d)
        if junit is not None:
            from umpc_cli.report.junit import write_junit

            write_junit(junit, d)
        render_verdict(o, d["verdict"])
