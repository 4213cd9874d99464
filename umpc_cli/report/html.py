"""``umpc report DIR``: one self-contained HTML page of what DIR holds.

Artifacts are read through the schema models (:mod:`bundle`); each section appears only
when its artifacts are there (:mod:`sections`). Figures are inline SVG, styles are
inline: the page loads nothing from the network.
"""

from __future__ import annotations

from pathlib import Path

from umpc_cli.artifacts.atomic import atomic_write_bytes
from umpc_cli.report.bundle import Bundle, ReportResult, Section, load_bundle
from umpc_cli.report.sections import build_sections

__all__ = ["ReportResult", "build_report", "build_sections", "load_bundle", "render_html"]


def render_html(bundle: Bundle, sections: list[Section]) -> str:
    """The page (jinja2, autoescaped; figures are trusted SVG from :mod:`figures`)."""
    import jinja2
    from markupsafe import Markup

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("umpc_cli.report", "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2", "html.j2"], default=True),
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["svg"] = Markup
    title_doc = next(d for d in (bundle.design, bundle.simulation, bundle.comparison,
                                 bundle.certificate) if d is not None)
    return env.get_template("report.html.j2").render(
        title=f"{title_doc['spec_name']} · {title_doc['method']}", doc=title_doc,
        folder=str(bundle.folder), sections=sections)


def build_report(folder: str | Path, out: str | Path | None = None) -> ReportResult:
    """``DIR/report.html`` (atomic write); returns its path and the section keys."""
    bundle = load_bundle(folder)
    sections = build_sections(bundle)
    path = Path(out) if out is not None else bundle.folder / "report.html"
    atomic_write_bytes(path, render_html(bundle, sections).encode("utf-8"))
    return ReportResult(path, [s.key for s in sections])
