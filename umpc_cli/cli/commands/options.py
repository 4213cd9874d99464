"""Options shared by the commands.

Help texts say each option's default; rich markup is on, so a literal ``[`` is ``\\[``.
Plain flags have ``metavar=""``: they take no value, so no ``<bool>`` is shown.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from umpc import method_names

SpecArg = Annotated[Path, typer.Argument(help="The problem spec (YAML, version 1).",
                                         show_default=False, metavar="SPEC")]
OutOpt = Annotated[Path | None, typer.Option(
    "-o", "--out", metavar="DIR",
    help="Output folder \\[default: ./umpc-out/<spec name>/].")]
JsonOpt = Annotated[bool, typer.Option(
    "--json", metavar="", show_default=False,
    help="Print the artifact summary as JSON on stdout, nothing else.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", metavar="", show_default=False,
                                        help="Print nothing but errors.")]
DebugOpt = Annotated[bool, typer.Option("--debug", metavar="", show_default=False,
                                        help="Show a traceback on errors.")]
MethodOpt = Annotated[str | None, typer.Option(
    "--method", "-m", metavar="METHOD",
    autocompletion=lambda: method_names(),
    help="Override controller.method: one of " + ", ".join(method_names())
    + " \\[default: controller.method of the spec].")]
RunsOpt = Annotated[int | None, typer.Option(
    "--runs", min=1, metavar="N",
    help="Monte Carlo runs; time and trajectories.npz grow linearly "
    "\\[default: simulation.runs of the spec, else 100].")]
StepsOpt = Annotated[int | None, typer.Option(
    "--steps", min=1, metavar="T",
    help="Closed-loop steps per run \\[default: simulation.steps of the spec, else 20].")]
SeedOpt = Annotated[int | None, typer.Option(
    "--seed", min=0, metavar="S",
    help="Root seed of every random draw; the same seed gives the same artifacts "
    "\\[default: simulation.seed of the spec, else 0].")]
JunitOpt = Annotated[Path | None, typer.Option(
    "--junit", metavar="FILE",
    help="Also write the checks as JUnit XML to FILE, one test case per check, for CI test "
    "reports; the exit code is unchanged \\[default: none].")]
TimeLimitOpt = Annotated[float | None, typer.Option(
    "--time-limit", metavar="SECONDS",
    help="Stop with exit 3, naming the stage, once this much wall time is spent "
    "\\[default: no limit].")]
WorkersOpt = Annotated[int | None, typer.Option(
    "--workers", metavar="N", show_default=False,
    help="Run the Monte Carlo chunks on a local Dask cluster of N worker processes (the "
    "same answer as in-process) \\[default: in-process].")]
SchedulerOpt = Annotated[str | None, typer.Option(
    "--scheduler", metavar="ADDRESS", show_default=False,
    help="Run the chunks on a running Dask cluster, e.g. tcp://127.0.0.1:8786 (exit 2 if "
    "it cannot be reached within UMPC_CONNECT_TIMEOUT seconds, default 5).")]
RedesignOpt = Annotated[bool, typer.Option(
    "--redesign", metavar="", show_default=False,
    help="Design afresh instead of reusing the design kept in the output folder by an "
    "earlier command for the same spec, method, options and umpc version.")]
ReferenceOpt = Annotated[str | None, typer.Option(
    "--reference", metavar="R|STEP:R;...",
    help="Setpoint of the tracked outputs (reference.outputs): R (entries comma-separated) "
    "or a piecewise-constant schedule STEP:R;STEP:R (first step 0, steps increasing), e.g. "
    "'0:1;100:-0.5' (smpc-mwps, mwcc-dp: one setpoint per mission) "
    "\\[default: reference / simulation.reference].")]
