"""The figures of a sweep's report, from a table prepared by :func:`dpcopt.bench.analysis.prepare`.

Each function draws on ``ax`` or, when it is None, on a new
``matplotlib.pyplot`` figure (so a notebook shows it inline), and returns the axes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from dpcopt.bench.analysis import profile, runtime_by_agents, success_by_agents

__all__ = ["plot_success", "plot_gap_distribution", "plot_runtime", "plot_profile"]

_STYLES = ("-", "--", ":", "-.")


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 4))
    return ax


def _colors(methods) -> dict:
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return {m: cmap(i % 10) for i, m in enumerate(sorted(methods))}


def plot_success(df: pd.DataFrame, *, ax=None):
    """Success rate against agents: one colour per method, one line style per map.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`dpcopt.bench.analysis.prepare`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new ``matplotlib.pyplot`` figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import pandas as pd
    >>> from dpcopt.bench.analysis import prepare
    >>> df = prepare(pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]}))
    >>> ax = plot_success(df)
    >>> sorted(line.get_label() for line in ax.get_lines())
    ['a', 'b']
    >>> import matplotlib.pyplot as plt
    >>> plt.close(ax.figure)
    """
    ax = _axes(ax)
    table = success_by_agents(df)
    colors = _colors(table["method"].unique())
    maps = sorted(table["map"].unique())
    for (mp, method), part in table.groupby(["map", "method"]):
        part = part.sort_values("agents")
        label = method if len(maps) == 1 else f"{method} ({mp})"
        ax.plot(
            part["agents"],
            part["success_rate"],
            _STYLES[maps.index(mp) % 4],
            marker="o",
            color=colors[method],
            label=label,
        )
    ax.set_xlabel("agents")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("Success rate (valid plan returned)")
    ax.legend(fontsize="small")
    return ax


def plot_gap_distribution(df: pd.DataFrame, *, ax=None):
    """The distribution of each method's gap to the virtual best bound (solved rows).

    One box per method that has a solved row.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`dpcopt.bench.analysis.prepare`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new ``matplotlib.pyplot`` figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import pandas as pd
    >>> from dpcopt.bench.analysis import prepare
    >>> df = prepare(pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]}))
    >>> ax = plot_gap_distribution(df)
    >>> [t.get_text() for t in ax.get_xticklabels()]
    ['a', 'b']
    >>> import matplotlib.pyplot as plt
    >>> plt.close(ax.figure)
    """
    ax = _axes(ax)
    methods = sorted(df["method"].unique())
    data = [
        df.loc[(df["method"] == m) & df["gap_vbb"].notna(), "gap_vbb"].to_numpy() for m in methods
    ]
    keep = [(m, d) for m, d in zip(methods, data) if len(d)]
    if keep:
        ax.boxplot([d for _, d in keep], showfliers=True)
        ax.set_xticks(range(1, len(keep) + 1), [m for m, _ in keep])
    ax.set_ylabel("gap to the virtual best bound")
    ax.set_title("Gap (cost - best proved bound) / cost")
    return ax


def plot_runtime(df: pd.DataFrame, *, ax=None):
    """Solve time against agents on a log scale: every solved row, and the median per method.

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`dpcopt.bench.analysis.prepare`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new ``matplotlib.pyplot`` figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import pandas as pd
    >>> from dpcopt.bench.analysis import prepare
    >>> df = prepare(pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]}))
    >>> ax = plot_runtime(df)
    >>> ax.get_yscale(), [line.get_label() for line in ax.get_lines()]
    ('log', ['a', 'b'])
    >>> import matplotlib.pyplot as plt
    >>> plt.close(ax.figure)
    """
    ax = _axes(ax)
    colors = _colors(df["method"].unique())
    solved = df[df["solved"]]
    for method, part in solved.groupby("method"):
        ax.scatter(
            part["agents"],
            part["solve_time"].clip(lower=1e-4),
            s=10,
            alpha=0.4,
            color=colors[method],
        )
    for method, part in runtime_by_agents(df).groupby("method"):
        ax.plot(
            part["agents"],
            part["median_solve_time"].clip(lower=1e-4),
            marker="o",
            color=colors[method],
            label=method,
        )
    ax.set_yscale("log")
    ax.set_xlabel("agents")
    ax.set_ylabel("solve time [s]")
    ax.set_title("Runtime of solved tasks (median line)")
    if len(solved):
        ax.legend(fontsize="small")
    return ax


def plot_profile(df: pd.DataFrame, *, measure: str = "cost", ax=None):
    """The Dolan-More performance profile on ``measure`` (``cost`` or ``solve_time``).

    Parameters
    ----------
    df : pandas.DataFrame
        A results table prepared by :func:`dpcopt.bench.analysis.prepare`.
    measure : {"cost", "solve_time"}
        The measure profiled (:func:`dpcopt.bench.analysis.profile`); the tau
        axis is logarithmic for ``solve_time`` ratios above 10.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default: a new ``matplotlib.pyplot`` figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import pandas as pd
    >>> from dpcopt.bench.analysis import prepare
    >>> df = prepare(pd.DataFrame({
    ...     "scenario": ["s1", "s1", "s2", "s2"], "map": "m", "agents": [2, 2, 3, 3],
    ...     "method": ["a", "b", "a", "b"], "status": ["optimal", "feasible", "optimal", "timeout"],
    ...     "valid": [True, True, True, None], "cost": [10.0, 12.0, 8.0, None],
    ...     "lower_bound": [10.0, 9.0, 8.0, None], "solve_time": [1.0, 0.5, 2.0, 5.0]}))
    >>> ax = plot_profile(df, measure="cost")
    >>> ax.get_title(), [line.get_label() for line in ax.get_lines()]
    ('Performance profile (cost)', ['a', 'b'])
    >>> import matplotlib.pyplot as plt
    >>> plt.close(ax.figure)
    """
    ax = _axes(ax)
    prof = profile(df, measure)
    colors = _colors(prof["method"].unique())
    for method, part in prof.groupby("method"):
        ax.step(part["tau"], part["fraction"], where="post", color=colors[method], label=method)
    ax.set_xlabel(f"tau (ratio to the best {measure.replace('_', ' ')})")
    ax.set_ylabel("fraction of instances")
    ax.set_ylim(-0.02, 1.02)
    if (
        measure == "solve_time"
        and len(prof)
        and np.isfinite(prof["tau"].max())
        and prof["tau"].max() > 10
    ):
        ax.set_xscale("log")
    ax.set_title(f"Performance profile ({measure.replace('_', ' ')})")
    ax.legend(fontsize="small")
    return ax
