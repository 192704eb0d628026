"""The figure of a method comparison (:func:`dpcopt.compare.compare_methods`).

The comparison is duck-typed (``rows`` with ``method``, ``status``, ``cost``,
``lower_bound``, ``gap_to_best``; ``best_bound``, ``scenario``, ``horizon``):
plotting imports nothing from the layers above the model.

Examples
--------
>>> import matplotlib.pyplot as plt
>>> from types import SimpleNamespace as NS
>>> row = NS(method="dpc", status="feasible", cost=10.0, lower_bound=8.0, gap_to_best=0.1)
>>> c = NS(rows=(row,), best_bound=9.0, scenario="demo", horizon=4)
>>> ax = plot_gaps(c)
>>> float(ax.get_ylim()[0])
0.0
>>> plt.close(ax.figure)
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["gap_text", "plot_gaps"]


def gap_text(gap: float) -> str:
    """A gap (a fraction) in percent, with the digits a small gap needs to not read as 0.

    Parameters
    ----------
    gap : float
        ``(cost - best_bound) / cost``, >= 0.

    Returns
    -------
    str

    Examples
    --------
    >>> [gap_text(g) for g in (0.0, 0.0018, 0.00004, 0.034, 0.25)]
    ['0%', '0.18%', '0.004%', '3.4%', '25%']
    """
    pct = 100.0 * gap
    if pct == 0.0:
        return "0%"
    if pct >= 10.0:
        return f"{pct:.0f}%"
    if pct >= 1.0:
        return f"{pct:.2g}%"
    if pct >= 0.01:
        return f"{pct:.2f}%"
    return f"{pct:.1g}%"  # one significant digit, never "0.00%"


def plot_gaps(comparison: Any, *, ax: Any = None, **kw: Any) -> Any:
    """Cost (bar) and lower bound (marker) per method, the best proved bound as a line.

    Parameters
    ----------
    comparison : Comparison
        From :func:`dpcopt.compare.compare_methods`.
    ax : matplotlib Axes, optional
        Default: a new figure through :mod:`matplotlib.pyplot` (shown inline in Jupyter).
    **kw
        Passed to :meth:`matplotlib.axes.Axes.bar` (e.g. ``color``).

    Returns
    -------
    matplotlib.axes.Axes
        The y-axis starts at 0, so bars are honest; above each bar, its status and
        its gap to the best bound in percent (small gaps keep their digits:
        ``0.18%``), on a white box over the best-bound line. The legend sits
        outside the axes, so it hides no marker.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.compare import Comparison, ComparisonRow
    >>> rows = (ComparisonRow("milp", "optimal", 10.0, 10.0, 0.0, 0.0, 0.5, 6),
    ...         ComparisonRow("dpc", "feasible", 12.0, None, None, 0.2, 0.1, 6))
    >>> c = Comparison("demo", 6, rows, best_bound=10.0, best_bound_method="milp")
    >>> ax = plot_gaps(c, color="0.6")
    >>> [t.get_text() for t in ax.get_xticklabels()], float(ax.get_ylim()[0])
    (['milp', 'dpc'], 0.0)
    >>> plt.close(ax.figure)
    """
    c = comparison
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(1.4 * len(c.rows) + 4.0, 3.6), layout="constrained")
    names = [r.method for r in c.rows]
    xs = list(range(len(names)))
    costs = [r.cost if r.cost is not None else math.nan for r in c.rows]
    bounds = [r.lower_bound if r.lower_bound is not None else math.nan for r in c.rows]
    ax.bar(xs, costs, **{"color": "0.75", "label": "cost", **kw})
    ax.plot(xs, bounds, "v", color="C0", markersize=9, linestyle="none", label="lower bound")
    if c.best_bound is not None:
        ax.axhline(c.best_bound, color="C3", lw=1, ls="--", label="best proved bound")
    line_z = max((a.get_zorder() for a in (*ax.lines, *ax.patches)), default=2.0)
    for x, r in zip(xs, c.rows):
        label = r.status if r.gap_to_best is None else f"{r.status}\ngap {gap_text(r.gap_to_best)}"
        top = r.cost if r.cost is not None else (r.lower_bound or 0.0)
        # Above the bar, clear of the bound's marker, on an opaque box over the
        # best-bound line: with small gaps all three sit at almost the same height.
        ax.annotate(
            label,
            (x, top),
            textcoords="offset points",
            xytext=(0, 7),
            ha="center",
            va="bottom",
            fontsize=9,
            zorder=line_z + 1,
            bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "none"},
        )
    ax.set_xticks(xs, names)
    finite = [v for v in costs + bounds if not math.isnan(v)]
    top = max(finite) if finite else 1.0
    ax.set_ylim(0.0, 1.25 * top if top > 0 else 1.0)  # room for the two-line labels
    ax.set_ylabel("cost")
    at = "horizon unknown" if c.horizon is None else f"horizon {c.horizon}"
    ax.set_title(f"{c.scenario or 'scenario'}: cost and bound per method ({at})")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax
