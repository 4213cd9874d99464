"""``umpc export DIR``: the designed controller as data (controller.json) and as C code."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from umpc_cli.cli.commands.options import DebugOpt, JsonOpt, QuietOpt, RedesignOpt

DirArg = Annotated[Path, typer.Argument(
    help="Output folder of umpc design (holds design.json).", show_default=False,
    metavar="DIR")]


def register(app: typer.Typer) -> None:
    @app.command("export")
    def export(
        folder: DirArg,
        fmt: Annotated[str, typer.Option(
            "--format", metavar="json|c",
            help="json: controller.json; c: also umpc_controller.h/.c (C99, no allocation) "
            "\\[default: json].", show_default=False)] = "json",
        law: Annotated[str, typer.Option(
            "--law", metavar="explicit|implicit|auto",
            help="explicit: the enumerated regions (exit 1 if they do not fit the budget); "
            "implicit: the QP solved online by DAQP, with its iteration certificate; auto: "
            "explicit where it fits and is verified, else implicit \\[default: auto].",
            show_default=False)] = "auto",
        out: Annotated[Path | None, typer.Option(
            "-o", "--out", metavar="OUT", help="Where to write \\[default: DIR].")] = None,
        spec: Annotated[Path | None, typer.Option(
            "--spec", metavar="SPEC",
            help="The spec design.json was made from \\[default: the file it records]; "
            "its sha256 must match.")] = None,
        max_regions: Annotated[int, typer.Option(
            "--max-regions", metavar="N", help="Budget of the explicit law's regions "
            "\\[default: 5000].", show_default=False)] = 5000,
        max_seconds: Annotated[float, typer.Option(
            "--max-seconds", metavar="S", help="Time budget of the enumeration "
            "\\[default: 120].", show_default=False)] = 120.0,
        certify_seconds: Annotated[float, typer.Option(
            "--certify-seconds", metavar="S", help="Time budget of the implicit law's "
            "iteration certificate \\[default: 60].", show_default=False)] = 60.0,
        json: JsonOpt = False, quiet: QuietOpt = False, debug: DebugOpt = False,
        redesign: RedesignOpt = False,
    ) -> None:
        """Export the online controller: its parametric QP, the explicit law where it can
        be enumerated exactly within the budget, else (or with --law implicit) the QP with
        DAQP's solver and a certificate of its iteration count; --format c writes it as C.

        A design whose checks failed is refused (exit 1).
        """
        import umpc
        from umpc_cli.cli.console import Output

        o = Output(json, quiet)
        run = umpc.export(folder, fmt, out=out, spec=spec, max_regions=max_regions,
                          max_seconds=max_seconds, redesign=redesign, law=law,
                          certify_seconds=certify_seconds)
        ex = run.document.get("explicit")
        if ex:
            en = ex["enumeration"]
            o.print(f"explicit law: {ex['count']} critical regions in {en['seconds']:.2f} s "
                    f"({en['facets_to_neighbours']} facets to neighbours, "
                    f"{en['facets_on_boundary']} on the feasible set's boundary)")
        imp = run.document.get("implicit")
        if imp:
            c = imp["certificate"]
            size = imp["qp_size"]
            worst = (f"certified worst case {c['worst_case_iterations']} iterations ({c['method']})"
                     if c["worst_case_iterations"] is not None else
                     f"iterations not certified (largest sampled {c['empirical_max_iterations']})")
            o.print(f"implicit law: QP of {size['variables']} variables and "
                    f"{size['inequalities']} inequalities solved by {imp['solver']}; {worst}")
        for note in run.notes:
            o.print(f"[yellow]note:[/yellow] {note}")
        for p in run.paths:
            o.print(f"wrote [bold]{p}[/bold]")
        o.result(run.summary())
