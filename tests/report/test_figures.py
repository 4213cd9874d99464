"""Figure layout: the violation plot shows the Clopper–Pearson upper bound as a line (not a
wall of bars when nothing is violated) and keeps its legend off the data."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection

from umpc_cli.core.verification.stats import clopper_pearson_vec
from umpc_cli.report.figures import violation_mpl


def _series(k: np.ndarray, runs: int, risk: float | None) -> tuple:
    lo, hi = clopper_pearson_vec(k, runs, 0.99)
    return k / runs, lo, hi, risk


def test_violation_plot_bound_is_a_line_and_legend_is_outside_the_axes() -> None:
    runs = 200
    zero = np.zeros(20)
    some = np.array([0, 3, 8, 12, 5] * 4, float)
    fig = violation_mpl([("state", *_series(zero, runs, None)),
                         ("input", *_series(some, runs, 0.05))], 0.99)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    assert not [c for c in ax.collections if isinstance(c, LineCollection)]  # no bars
    bound = [ln for ln in ax.get_lines() if "upper bound" in (ln.get_label() or "")]
    assert len(bound) == 2
    _, hi = clopper_pearson_vec(zero, runs, 0.99)
    assert np.allclose(bound[0].get_ydata(), hi)
    assert ax.get_legend() is None and len(fig.legends) == 1
    r = fig.canvas.get_renderer()  # the Agg canvas drawn above
    leg, box = fig.legends[0].get_window_extent(r), ax.get_window_extent(r)
    assert leg.y1 <= box.y0 + 1  # the legend lies below the axes: it covers no data
