"""Report figures: matplotlib (Agg, object API, no pyplot state) → inline, deterministic SVG.

Every function takes plain arrays and returns a :class:`Figure` whose ``svg`` is an
``<svg>`` element ready to embed (no XML prolog, no metadata, glyphs as paths so no font
is needed, clip-path ids salted per figure so several figures can share one page).
Set names follow the thesis: 𝒳_f, 𝒳_O, 𝒵_f, z₀⁰(x_k), V̄_N⁰.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import matplotlib as mpl  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure as MplFigure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from umpc_cli.core.sets.polytope import HPolytope  # noqa: E402
from umpc_cli.errors import UmpcError  # noqa: E402

PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22")
RC = {"font.size": 10, "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False,
      "axes.spines.right": False, "legend.fontsize": 9, "legend.framealpha": 0.85,
      "svg.fonttype": "path", "svg.image_inline": True, "path.simplify": True}
SET_LABELS = {"X": r"$\mathcal{X}$", "X_f": r"$\mathcal{X}_f$", "X_O": r"$\mathcal{X}_O$",
              "S": r"$\mathcal{S}$", "Z_f": r"$\mathcal{Z}_f$", "Z": r"$\mathcal{Z}$",
              "R_x": r"$\mathcal{R}_x$", "R_u": r"$\mathcal{R}_u$", "V": r"$\mathcal{V}$",
              "X_1": r"$\mathcal{X}_1$"}


@dataclass(frozen=True, slots=True)
class Figure:
    """One embedded figure: a stable ``key``, a caption and the ``<svg>`` markup."""

    key: str
    caption: str
    svg: str


@dataclass(frozen=True, slots=True)
class Region:
    """A 2-D set to draw: ``name`` (thesis key), polygon vertices (ccw), style hints."""

    name: str
    vertices: np.ndarray
    label: str
    filled: bool = True
    dashed: bool = False
    color: str | None = None  # default: by position in the drawn list


def plain(text: str) -> str:
    """Text from a spec or an artifact (a name, a unit, a method) as matplotlib shows it
    literally: every ``$`` escaped, so none of it is ever parsed as mathtext (an odd
    ``$`` or deep braces would make the report fail)."""
    return str(text).replace("\0", "").replace("$", r"\$")


def set_label(name: str) -> str:
    """Thesis symbol of a design set (mathtext), or the raw name."""
    return SET_LABELS.get(name, plain(name).replace("_", r"\_"))


def _svg(fig: MplFigure, key: str) -> str:
    buf = io.StringIO()
    with mpl.rc_context({"svg.hashsalt": f"umpc-{key}"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None},
                    bbox_inches="tight")
    text = buf.getvalue()
    text = text[text.index("<svg"):]
    text = re.sub(r"\s*<metadata>.*?</metadata>", "", text, flags=re.S)
    return text.strip()


def _new(width: float = 7.2, height: float = 4.4, ncols: int = 1, nrows: int = 1):  # noqa: ANN202
    with mpl.rc_context(RC):
        fig = MplFigure(figsize=(width, height), layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def render(fig: MplFigure, key: str, caption: str) -> Figure:
    """Serialize a finished matplotlib figure."""
    with mpl.rc_context(RC):
        return Figure(key, caption, _svg(fig, key))


# --- geometry ---------------------------------------------------------------------------


def box_rows(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``{x : lower ≤ x ≤ upper}`` as rows ``A x ≤ b``."""
    n = lower.size
    return np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([upper, -lower])


def polygon(A: np.ndarray, b: np.ndarray, box: tuple[np.ndarray, np.ndarray]
            ) -> np.ndarray | None:
    """Counter-clockwise vertices of ``{x : A x ≤ b}`` clipped to the plotting box.

    ``None`` when the clipped set is empty or flat (nothing to draw).
    """
    Ab, bb = box_rows(*box)
    P = HPolytope(np.vstack([A, Ab]), np.concatenate([b, bb]))
    try:
        V = P.vertices()
    except (UmpcError, ValueError, RuntimeError):
        return None
    if V.shape[0] < 3:
        return None
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def bounding_box(points: Sequence[np.ndarray], pad: float = 0.06
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box around all points (rows), padded by a fraction of its size."""
    P = np.vstack([np.asarray(p, dtype=float).reshape(-1, 2) for p in points if np.size(p)])
    P = P[np.all(np.isfinite(P), axis=1)]
    lo, hi = P.min(axis=0), P.max(axis=0)
    span = np.maximum(hi - lo, 1e-3 * np.maximum(1.0, np.abs(hi).max()))
    return lo - pad * span, hi + pad * span


def _draw_regions(ax, regions: Sequence[Region]) -> None:  # noqa: ANN001
    for i, r in enumerate(regions):
        color = r.color or PALETTE[i % len(PALETTE)]
        V = np.vstack([r.vertices, r.vertices[:1]])
        if r.filled:
            ax.fill(V[:, 0], V[:, 1], color=color, alpha=0.12, lw=0)
        ax.plot(V[:, 0], V[:, 1], color=color, lw=1.4, ls="--" if r.dashed else "-",
                label=r.label)


def _finish_2d(ax, box, title: str, labels: tuple[str, str] | None = None,  # noqa: ANN001
               legend: bool = True) -> None:
    ax.set_xlim(box[0][0], box[1][0])
    ax.set_ylim(box[0][1], box[1][1])
    xl, yl = labels or (r"$x_1$", r"$x_2$")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(title)
    if legend:
        ax.legend(loc="best")


def _legend_outside(fig, ax, ncol: int = 2) -> None:  # noqa: ANN001
    """The legend below the axes, where it cannot cover data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False)


# --- n = 2 -----------------------------------------------------------------------------


def sets_figure(key: str, regions: Sequence[Region], box, title: str, caption: str,  # noqa: ANN001
                point: np.ndarray | None = None, labels: tuple[str, str] | None = None
                ) -> Figure:
    """The design's sets in the plane (thesis Fig. 3.1 without trajectories)."""
    fig, axes = _new()
    ax = axes[0, 0]
    _draw_regions(ax, regions)
    if point is not None:
        ax.plot(*point, "k*", ms=9, label=r"$x_0$")
    _finish_2d(ax, box, title, labels)
    return render(fig, key, caption)


def projections_figure(key: str, panels: Sequence[tuple[Sequence[Region], tuple, tuple[str, str]]],
                       title: str, caption: str) -> Figure:
    """Sets of n ≥ 3 states: one panel per coordinate pair (regions, box, axis labels)."""
    fig, axes = _new(width=max(4.0 * len(panels), 6.0), height=4.2, ncols=len(panels))
    for ax, (regions, box, labels) in zip(axes.flat, panels, strict=True):
        _draw_regions(ax, regions)
        _finish_2d(ax, box, f"{labels[0]} – {labels[1]}", labels, legend=False)
    _legend_outside(fig, axes.flat[0], ncol=6)
    fig.suptitle(title)
    return render(fig, key, caption)


def tightened_figure(key: str, base: Region | None, layers: Sequence[tuple[int, np.ndarray]],
                     box, title: str, caption: str, zoom=None,  # noqa: ANN001
                     labels: tuple[str, str] | None = None) -> Figure:
    """Nested tightened sets 𝒳_k (one outline per prediction step k, light → dark); with
    ``zoom`` (a box) a second panel magnifies where the tightening is visible."""
    fig, axes = _new(width=9.6 if zoom is not None else 7.2,
                     ncols=2 if zoom is not None else 1)
    cmap = mpl.colormaps["viridis"]
    K = max(len(layers) - 1, 1)
    for ax, b, t in ((axes[0, 0], box, title), *(((axes[0, 1], zoom, "zoom"),)
                                                  if zoom is not None else ())):
        if base is not None:
            _draw_regions(ax, [base])
        for j, (k, V) in enumerate(layers):
            V = np.vstack([V, V[:1]])
            label = (rf"$\mathcal{{X}}_{{{k}}}$ (tightened)" if j in (0, len(layers) - 1)
                     else None)
            ax.plot(V[:, 0], V[:, 1], color=cmap(0.9 * j / K), lw=1.0, label=label)
        _finish_2d(ax, b, t, labels, legend=False)
    if zoom is not None:
        lo, hi = zoom
        axes[0, 0].add_patch(Rectangle(lo, *(hi - lo), fill=False, ec="k", lw=0.8))
    _legend_outside(fig, axes[0, 0], ncol=3)
    return render(fig, key, caption)


def trajectories_figure(key: str, regions: Sequence[Region], x: np.ndarray,
                        z: np.ndarray | None, box, title: str, caption: str,  # noqa: ANN001
                        labels: tuple[str, str] | None = None) -> Figure:
    """Sampled closed-loop trajectories over the sets (thesis Figs. 3.1, 4.1, 7.2)."""
    fig, axes = _new()
    ax = axes[0, 0]
    _draw_regions(ax, regions)
    for r in range(x.shape[0]):
        ax.plot(x[r, :, 0], x[r, :, 1], color="0.35", lw=0.7, alpha=0.55,
                label=rf"$x_k$ ({x.shape[0]} sampled runs)" if r == 0 else None)
    if z is not None:
        zz = z[: min(8, z.shape[0])].reshape(-1, 2)
        ax.plot(zz[:, 0], zz[:, 1], "o", color="#d62728", ms=2.5, label=r"nominal $z_0^0(x_k)$")
    ax.plot(*x[0, 0], "k*", ms=9, label=r"$x_0$")
    _finish_2d(ax, box, title, labels)
    return render(fig, key, caption)


def tube_figure(key: str, x: np.ndarray, z: np.ndarray, k: int,
                section: tuple[str, np.ndarray] | None, regions: Sequence[Region], box,  # noqa: ANN001
                title: str, caption: str) -> Figure:
    """Nominal z₀⁰(x_j), states x_j of one run, and at step k the stored cross-section."""
    fig, axes = _new(ncols=2, width=9.6)
    whole, zoom = axes[0, 0], axes[0, 1]
    _draw_regions(whole, regions)
    for ax in (whole, zoom):
        ax.plot(x[:, 0], x[:, 1], "-", color="0.3", lw=1, marker=".", ms=4, label=r"$x_j$")
        ax.plot(z[:, 0], z[:, 1], "o", color="#d62728", ms=3.5, mfc="none",
                label=r"$z_0^0(x_j)$")
        for j in range(z.shape[0]):
            ax.plot([x[j, 0], z[j, 0]], [x[j, 1], z[j, 1]], color="#d62728", lw=0.5, alpha=0.6)
    pts = [x[k], z[k], x[k + 1]]
    if section is not None:
        name, V = section
        W = np.vstack([V, V[:1]]) + z[k]
        for ax in (whole, zoom):
            ax.fill(W[:, 0], W[:, 1], color="#1f77b4", alpha=0.2, lw=0)
            ax.plot(W[:, 0], W[:, 1], color="#1f77b4", lw=1.2,
                    label=rf"$z_0^0(x_{{{k}}}) \oplus$ {name}")
        pts.append(W)
    for ax in (whole, zoom):
        ax.plot(*x[k], "s", color="k", ms=6, mfc="none", label=rf"$x_{{{k}}}$ (step {k})")
    _finish_2d(whole, box, title)
    zbox = bounding_box(pts, pad=0.35)
    _finish_2d(zoom, zbox, f"zoom on step {k}")
    return render(fig, key, caption)


def predicted_tube_figure(key: str, centres: np.ndarray, nominal: np.ndarray,
                          sections: Sequence[np.ndarray], x_next: np.ndarray | None,
                          regions: Sequence[Region], title: str, caption: str,
                          labels: tuple[str, str] | None = None,
                          outer: Sequence[np.ndarray] | None = None) -> Figure:
    """The predicted tube at one step (thesis Fig. 3.2): cross-sections around their
    centres, the nominal predictions z_k and the state actually reached next; with output
    feedback also ``outer``, the cross-sections of the true state (the tube of x̂ ⊕ E)."""
    fig, axes = _new(width=7.2, height=5.0)
    ax = axes[0, 0]
    pts = [centres, nominal]
    for j, (c, V) in enumerate(zip(centres, outer or (), strict=False)):
        P = np.vstack([V, V[:1]]) + c
        ax.plot(P[:, 0], P[:, 1], color="#2ca02c", lw=0.8, ls="--",
                label=r"tube of the true state $X_k \oplus \mathcal{E}$" if j == 0 else None)
        pts.append(P)
    for j, (c, V) in enumerate(zip(centres, sections, strict=True)):
        P = np.vstack([V, V[:1]]) + c
        ax.fill(P[:, 0], P[:, 1], color="#1f77b4", alpha=0.12, lw=0)
        ax.plot(P[:, 0], P[:, 1], color="#1f77b4", lw=0.8,
                label=r"tube $X_k$" if j == 0 else None)
        pts.append(P)
    ax.plot(centres[:, 0], centres[:, 1], "-", color="#1f77b4", lw=1, marker=".", ms=4,
            label=r"centres $z_k + \bar s_k$")
    ax.plot(nominal[:, 0], nominal[:, 1], "o", color="#d62728", ms=3.5, mfc="none",
            label=r"nominal $z_k$")
    if x_next is not None:
        ax.plot(*x_next, "s", color="k", ms=6, mfc="none", label="next state reached")
        pts.append(x_next[None, :])
    box = bounding_box(pts, pad=0.08)
    _draw_regions(ax, regions)
    _finish_2d(ax, box, title, labels)
    return render(fig, key, caption)


def domains_figure(key: str, polygons: dict[str, np.ndarray], x0: np.ndarray | None,
                   caption: str) -> Figure:
    """Effective domains C_N of the compared methods (thesis Fig. 3.1)."""
    regions = [Region(k, V, rf"$\mathcal{{C}}_N$: {plain(k)}", filled=i == 0, dashed=i % 2 == 1)
               for i, (k, V) in enumerate(polygons.items())]
    pts = [r.vertices for r in regions] + ([x0] if x0 is not None else [])
    return sets_figure(key, regions, bounding_box(pts), "Effective domains", caption, x0)


# --- time series -----------------------------------------------------------------------


def series_grid(key: str, data: np.ndarray, symbol: str,
                bounds: Sequence[tuple[float | None, float | None]], caption: str,
                ncols: int = 4, start: int = 0, names: Sequence[str] | None = None,
                dt: float | None = None,
                references: Sequence[tuple[np.ndarray, np.ndarray]] | None = None) -> Figure:
    """Per-component trajectories (runs × steps × d) against their bounds, small multiples;
    panels titled by ``names`` (with units), time in seconds when ``dt`` is given;
    ``references[i] = (r_k, y*_k)`` draws component i's setpoint (black, solid steps) and
    the admissible target it steers to (green, dotted)."""
    d = data.shape[2]
    ncols = min(ncols, d)
    nrows = -(-d // ncols)
    fig, axes = _new(width=max(2.6 * ncols, 6.0), height=max(1.9 * nrows + 0.4, 2.8),
                     ncols=ncols, nrows=nrows)
    t = np.arange(start, start + data.shape[1]) * (dt if dt else 1)
    for i in range(nrows * ncols):
        ax = axes.flat[i]
        if i >= d:
            ax.set_visible(False)
            continue
        ax.plot(t, data[:, :, i].T, color="#1f77b4", lw=0.7, alpha=0.5)
        if references is not None:
            r, target = references[i]
            ax.step(t, r, where="post", color="black", lw=1.1, label="setpoint r")
            ax.step(t, target, where="post", color="#2ca02c", lw=1.4, ls=":",
                    label="admissible target y*")
            if i == 0:
                ax.legend(fontsize=7, loc="best")
        for v in bounds[i]:
            if v is not None:
                ax.axhline(v, color="#d62728", ls="--", lw=1)
        ax.set_title(names[i] if names else rf"${symbol}_{{{i + 1}}}$", fontsize=9)
        ax.set_xlabel("time t [s]" if dt else r"step $k$")
    fig.suptitle(rf"${symbol}_k$ ({data.shape[0]} runs; dashed: bounds)")
    return render(fig, key, caption)


def norms_figure(key: str, z: np.ndarray, x: np.ndarray, caption: str,
                 dt: float | None = None) -> Figure:
    """‖z₀⁰(x_k)‖ and ‖x_k‖ per step (thesis Fig. 3.4), log scale; time in s with ``dt``."""
    fig, axes = _new(height=3.8)
    ax = axes[0, 0]
    kz, kx = np.arange(z.shape[1]) * (dt or 1), np.arange(x.shape[1]) * (dt or 1)
    nz, nx = np.linalg.norm(z, axis=2), np.linalg.norm(x, axis=2)
    ax.semilogy(kx, nx.T, color="0.5", lw=0.7, alpha=0.5)
    ax.semilogy(kz, nz.T, color="#d62728", lw=0.9, alpha=0.6)
    ax.semilogy([], [], color="0.5", label=r"$\|x_k\|_2$")
    ax.semilogy([], [], color="#d62728", label=r"$\|z_0^0(x_k)\|_2$")
    ax.set_xlabel("time t [s]" if dt else r"step $k$")
    ax.set_ylabel("norm")
    ax.set_title(r"$\|z_0^0(x_k)\|$ and $\|x_k\|$")
    ax.legend()
    return render(fig, key, caption)


def violation_figure(key: str, series: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray,
                                                      float | None]], confidence: float | None,
                     caption: str) -> Figure:
    """Per-step violation rates with Clopper–Pearson intervals against the risk level.

    ``series`` rows: (label, rate, lower, upper, risk). The interval is a light band with
    its upper end as a line (what the runs can resolve: with no violation it is the bound
    a zero count allows, not a measured rate); the legend sits below the axes.
    """
    fig = violation_mpl(series, confidence)
    return render(fig, key, caption)


def violation_mpl(series: Sequence[tuple[str, np.ndarray, np.ndarray, np.ndarray,
                                         float | None]], confidence: float | None) -> MplFigure:
    """The matplotlib figure of :func:`violation_figure` (for tests of its layout)."""
    fig, axes = _new(height=4.2)
    ax = axes[0, 0]
    level = f"{confidence:.0%} " if confidence is not None else ""
    for i, (label, rate, lo, hi, risk) in enumerate(series):
        c = PALETTE[i]
        k = np.arange(1, rate.size + 1)
        ax.fill_between(k, lo, hi, step="mid", color=c, alpha=0.07, lw=0)
        ax.step(k, hi, where="mid", color=c, lw=1.2, ls=":",
                label=f"{label}: {level}Clopper–Pearson upper bound")
        ax.plot(k, rate, "o-", color=c, ms=3.5, lw=1.0, label=f"{label}: violation rate")
        if risk is not None:
            ax.axhline(risk, color=c, ls="--", lw=1.2,
                       label=rf"{label}: risk $\varepsilon$ = {risk:g}")
    ax.set_xlabel(r"step $k$")
    ax.set_ylabel("fraction of runs")
    ax.set_ylim(bottom=0)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_title("Per-step constraint violation rates")
    _legend_outside(fig, ax, ncol=2)
    return fig


def value_figure(key: str, curves: dict[str, Sequence[float | None]], ylabel: str,
                 caption: str, subtitle: str | None = None) -> Figure:
    """Averaged value function per step (thesis Fig. 3.3); ``subtitle`` says from which x₀."""
    fig, axes = _new(height=3.8)
    ax = axes[0, 0]
    values = []
    for i, (label, v) in enumerate(curves.items()):
        y = np.array([np.nan if e is None else e for e in v], dtype=float)
        values.append(y[np.isfinite(y)])
        ax.plot(np.arange(y.size), y, "o-", ms=3, lw=1.2, color=PALETTE[i % 10],
                label=plain(label))
    y = np.concatenate(values) if values else np.zeros(0)
    if y.size and y.min() >= 0 and y.max() > 0:
        small = y[y > 0].min()
        if y.min() > 0:
            ax.set_yscale("log")
        elif y.max() > 1e3 * small:
            ax.set_yscale("symlog", linthresh=max(small, 1e-9 * y.max()))
    ax.set_xlabel(r"step $k$")
    ax.set_ylabel(ylabel)
    ax.set_title(f"Averaged value function {ylabel}" + (f" — {subtitle}" if subtitle else ""))
    ax.legend()
    return render(fig, key, caption)


def stagewise_figure(key: str, p: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     needed: float | None, caption: str) -> Figure:
    """Per-stage P[x_t ∈ 𝕊] with intervals and the stage-wise level (7.8)."""
    fig, axes = _new(height=3.4)
    ax = axes[0, 0]
    t = np.arange(1, p.size + 1)
    ax.errorbar(t, p, yerr=[p - lo, hi - p], fmt="o", ms=4, capsize=3, color="#1f77b4",
                label=r"$\hat P[x_t \in \mathbb{S}]$ (Clopper–Pearson)")
    if needed is not None:
        ax.axhline(needed, color="#d62728", ls="--", label=f"stage-wise level (7.8) = {needed:.4f}")
    ax.set_xlabel(r"stage $t$")
    ax.set_ylabel("probability")
    ax.set_title("Stage-wise probabilities of safety")
    ax.legend()
    return render(fig, key, caption)
