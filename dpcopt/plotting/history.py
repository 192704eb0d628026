"""DPC's convergence history drawn: cost, violation and largest weight per iteration.

The records are those of :mod:`dpcopt.dpc.history` (``Result.extra["history"]``).

Examples
--------
>>> h = [{"iteration": 0, "phase": "consensus", "cost": 10.0, "violation": 2.0,
...       "violated_pairs": 1, "max_weight": 0.0},
...      {"iteration": 1, "phase": "improve", "cost": 11.0, "violation": 0.0,
...       "violated_pairs": 0, "max_weight": 1.0}]
>>> p = plot_history(h)
>>> p, p["cost"].get_ylabel()
(Panels('cost', 'violation', 'max_weight'), 'total cost')
>>> import matplotlib.pyplot as plt; plt.close(p.figure)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from dpcopt.plotting._figure import Panels, new_figure, panel_axes

__all__ = ["plot_history"]

_SERIES = (
    ("cost", "total cost"),
    ("violation", "total violation"),
    ("max_weight", "largest weight"),
)


def plot_history(history: Sequence[Mapping[str, Any]], *, ax: Any = None) -> Panels:
    """Total cost, total violation (with the violated pairs) and largest weight per iteration.

    Parameters
    ----------
    history : sequence of dict
        ``Result.extra["history"]`` of a DPC run (keys
        :data:`dpcopt.dpc.history.HISTORY_KEYS`).
    ax : three matplotlib Axes, optional
        None: a new pyplot figure with three panels sharing the x axis.

    Returns
    -------
    Panels
        Named ``cost``, ``violation``, ``max_weight``.

    Raises
    ------
    ValueError
        An empty history, or ``ax`` that is not three axes.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> history = [
    ...     {"iteration": 0, "phase": "repair", "horizon": 4, "cost": 9.0, "violation": 2.0,
    ...      "violated_pairs": 1, "max_weight": 1.0},
    ...     {"iteration": 1, "phase": "improve", "horizon": 5, "cost": 10.0, "violation": 0.0,
    ...      "violated_pairs": 0, "max_weight": 2.0}]
    >>> panels = plot_history(history)
    >>> panels.names, panels["cost"].get_title()
    (('cost', 'violation', 'max_weight'), 'DPC convergence')
    >>> plt.close(panels.figure)
    """
    if not history:
        raise ValueError("history is empty: nothing to plot")
    names = tuple(key for key, _ in _SERIES)

    def make() -> tuple[Any, Any]:
        fig = new_figure(figsize=(6.4, 6.4))
        return fig, fig.subplots(3, 1, sharex=True)

    fig, axes = panel_axes(ax, names, make, what="plot_history")
    it = [int(h["iteration"]) for h in history]
    for a, (key, label) in zip(axes, _SERIES):
        a.plot(it, [float(h[key]) for h in history], marker=".", lw=1)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    improve = [i for i, h in zip(it, history) if h.get("phase") == "improve"]
    if improve:
        for a in axes:
            a.axvspan(min(improve) - 0.5, max(improve) + 0.5, color="0.9", zorder=0)
        axes[0].text(
            min(improve) - 0.4,
            0.97,
            "improvement",
            transform=axes[0].get_xaxis_transform(),
            va="top",
            fontsize=8,
        )
    for i, (prev, h) in enumerate(zip(history, history[1:]), start=1):
        if h.get("horizon") != prev.get("horizon"):  # DPC extended the horizon here
            for a in axes:
                a.axvline(it[i] - 0.5, color="0.5", ls="--", lw=0.8)
            axes[0].text(
                it[i] - 0.4,
                0.03,
                f"horizon {h.get('horizon')}",
                fontsize=8,
                transform=axes[0].get_xaxis_transform(),
            )
    pairs = [int(h["violated_pairs"]) for h in history]
    twin = axes[1].twinx()
    twin.step(it, pairs, where="mid", color="tab:red", lw=0.8)
    twin.set_ylabel("violated pairs", color="tab:red")
    axes[-1].set_xlabel("iteration")
    axes[0].set_title("DPC convergence")
    return Panels(fig, axes, names)
