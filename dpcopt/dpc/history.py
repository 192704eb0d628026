"""DPC's convergence history: one record per iteration, and a plot of it.

Each record (a plain dict, so that it serialises as JSON in ``Result.extra``) has

- ``iteration``: counts the records from 0; a stage (:mod:`dpcopt.dpc.start`)
  records its starting plan, then one record per sweep of best responses, then
  one per improvement sweep;
- ``phase``: ``"start"`` (the prioritized plan, before repair), ``"consensus"``
  (soft constraints, growing weights) or ``"improve"`` (hard constraints, only
  valid and cheaper changes accepted);
- ``horizon``: the horizon the iteration ran at (it grows when DPC extends it);
- ``cost``: the plan's total cost by the scenario's rule;
- ``violation``: the sum of all hinges over pairs and steps (0: a valid plan);
- ``violated_pairs``: how many pairs violate a constraint at some step;
- ``max_weight``: the largest weight ``W[k, l, t]``;
- ``replanned``: how many agents computed a best response;
- ``time``: seconds since the method started;
- ``cpu_time``: CPU seconds of the process since the method started
  (``time.process_time``; below ``time`` on a loaded machine);
- ``valid``: the record's plan has no violation;
- ``best_cost``: the lowest cost of a valid plan so far (``None`` before the
  first), never increasing: the anytime curve, cost against ``time``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["HISTORY_KEYS", "plot_history"]

HISTORY_KEYS = (
    "iteration",
    "phase",
    "horizon",
    "cost",
    "violation",
    "violated_pairs",
    "max_weight",
    "replanned",
    "time",
    "cpu_time",
    "valid",
    "best_cost",
)


def plot_history(history: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """Draw total cost, total violation and largest weight per iteration to an image file.

    Parameters
    ----------
    history : sequence of dict
        ``Result.extra["history"]`` of a DPC run (keys :data:`HISTORY_KEYS`).
    path : str or Path
        Output file; the format follows the suffix (``.png``, ``.svg``, ``.pdf``).

    Returns
    -------
    Path
        The file written.

    Examples
    --------
    >>> import tempfile, os
    >>> h = [{"iteration": 0, "phase": "consensus", "cost": 10.0, "violation": 2.0,
    ...       "violated_pairs": 1, "max_weight": 0.0},
    ...      {"iteration": 1, "phase": "improve", "cost": 11.0, "violation": 0.0,
    ...       "violated_pairs": 0, "max_weight": 1.0}]
    >>> out = plot_history(h, os.path.join(tempfile.mkdtemp(), "h.png"))
    >>> out.stat().st_size > 0
    True
    """
    if not history:
        raise ValueError("history is empty: nothing to plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    it = [int(h["iteration"]) for h in history]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(6.4, 6.4))
    try:
        series = (
            ("cost", "total cost"),
            ("violation", "total violation"),
            ("max_weight", "largest weight"),
        )
        for ax, (key, label) in zip(axes, series):
            ax.plot(it, [float(h[key]) for h in history], marker=".", lw=1)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        improve = [i for i, h in zip(it, history) if h.get("phase") == "improve"]
        if improve:
            for ax in axes:
                ax.axvspan(min(improve) - 0.5, max(improve) + 0.5, color="0.9", zorder=0)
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
                for ax in axes:
                    ax.axvline(it[i] - 0.5, color="0.5", ls="--", lw=0.8)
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
        fig.tight_layout()
        path = Path(path)
        fig.savefig(path)
    finally:
        plt.close(fig)
    return path
