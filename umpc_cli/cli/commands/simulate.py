"""``umpc simulate SPEC``: closed-loop Monte Carlo → simulation.json, trajectories.npz."""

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
    RunsOpt,
    SchedulerOpt,
    SeedOpt,
    SpecArg,
    StepsOpt,
    TimeLimitOpt,
    WorkersOpt,
)
from umpc_cli.cli.console import Output, junit_on_failure, render_verdict, table
from umpc_cli.cli.progress import stage_lines


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def simulate(
        spec: SpecArg, out: OutOpt = None,
        runs: RunsOpt = None, steps: StepsOpt = None, seed: SeedOpt = None,
        method: MethodOpt = None,
        policy: Annotated[str | None, typer.Option(
            "--policy", help="mwcc-dp: which policy to run (lp, lagrangian, unconstrained, "
            "mixture) \\[default: lp].")] = None,
        disturbance: Annotated[str | None, typer.Option(
            "--disturbance", help="Draw w as: uniform, vertices, gaussian, truncated_gaussian, "
            "moments, samples \\[default: the spec's disturbance.distribution].")] = None,
        reference: ReferenceOpt = None,
        workers: WorkersOpt = None, scheduler: SchedulerOpt = None,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
        time_limit: TimeLimitOpt = None, junit: JunitOpt = None, redesign: RedesignOpt = False,
    ) -> None:
        """Closed-loop Monte Carlo with the designed controller."""
        import numpy as np

        import umpc

        o = Output(json, quiet)
        with stage_lines(o) as on_stage, junit_on_failure(junit, "simulate", spec):
            run = umpc.simulate(spec, runs, steps, seed, method=method, policy=policy,
                                disturbance=disturbance, out=out if out is not None else True,
                                workers=workers, scheduler=scheduler, time_limit=time_limit,
                                on_stage=on_stage, progress=o.progress, notice=o.print,
                                redesign=redesign, reference=reference)
        doc = run.summary
        sv, uv = np.asarray(doc["state_violation_rate"]), np.asarray(doc["input_violation_rate"])
        sol = doc["solver"]
        law = run.design.core.problem.initial_state
        o.print(table(f"{doc['spec_name']} · {run.design.method}: {doc['runs']} runs × "
                      f"{doc['steps']} steps", ["quantity", "value"], [
            *([["initial states", law.describe()]] if law is not None else []),
            ["max state violation rate", f"{sv.max(initial=0):.4g}"],
            ["max input violation rate", f"{uv.max(initial=0):.4g}"],
            *[[f"max {g} violation rate", f"{max(doc[f'{g}_violation_rate'], default=0):.4g}"]
              for g in ("input_rate", "output", "mixed")
              if doc.get(f"{g}_violation_rate") is not None],
            *[[f"max {k} excess (A x − b)", f"{v:.3g}"]
              for k, v in doc["max_excess"].items() if v is not None and v > 0],
            ["mission success rate", f"{doc['mission_success_rate']:.6g}"],
            ["mean closed-loop cost", f"{doc['mean_cost']:.6g}"],
            *[[f"entry step into {k}", str(v)] for k, v in doc["entry_step"].items()],
            ["solver statuses", str(sol["status_counts"])],
            ["fallbacks", str(sol["fallbacks"])],
            ["solve time median / p95 [µs]", f"{1e6 * sol['solve_time_s']['median']:.1f} / "
                                             f"{1e6 * sol['solve_time_s']['p95']:.1f}"],
            *([["simulated time \\[s]", f"{doc['steps'] * doc['dt']:g} (dt = {doc['dt']:g} s)"]]
              if doc.get("dt") else []),
            ["wall time \\[s]", f"{doc['timings_s']['total']:.3f}"],
        ]))
        for name, v in doc["chance_constraints"].items():
            if name != "mission":
                kind = ("hard constraint (no violation allowed)" if v["risk"] == 0
                        else f"chance constraint, risk {v['risk']}")
                o.print(f"{name} constraints: {kind} — "
                        + ("[green]met[/green]" if v["met"] else
                           f"[red]violated at steps {v['failed_steps']}[/red]"))
        ctl = sol.get("controller") or {}
        if ctl.get("fallback_by"):
            by = ", ".join(f"{k} {v}" for k, v in ctl["fallback_by"].items())
            o.print(f"online solves: {ctl.get('solves', '?')}, fallbacks {ctl.get('fallbacks', 0)}"
                    f" ({by})")
        for c in doc["closed_loop_checks"]:
            mark = "[green]✓[/green]" if c["ok"] else "[red]✗[/red]"
            o.print(f"{mark} {c['name']}: {c['detail']}")
        o.print(f"wrote [bold]{run.path}[/bold] and trajectories.npz")
        o.result(doc)
        if junit is not None:
            from umpc_cli.report.junit import write_junit

            write_junit(junit, doc)
        render_verdict(o, doc["verdict"])
