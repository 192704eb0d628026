"""Distributed DPC's history: total violation and cost per round, and the messages sent."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["plot_protocol_history"]


def _history(obj: Any) -> Sequence[Mapping[str, Any]]:
    extra = getattr(obj, "extra", None)
    history = extra.get("history") if isinstance(extra, Mapping) else obj
    if not isinstance(history, Sequence) or not history:
        raise ValueError("expected a distributed DPC result or its non-empty history")
    if "round" not in history[0]:
        raise ValueError("not a distributed DPC history (its records have no 'round')")
    return history


def plot_protocol_history(result_or_history: Any, *, ax: Any = None, **kw: Any) -> Any:
    """Draw total violation (left axis) and total cost (right axis) against the round.

    The agents' decisions are marked along the bottom (how many have decided),
    and the legend gives the hop transmissions sent and lost.

    Parameters
    ----------
    result_or_history : Result or sequence of dict
        A result of ``dpcopt.solve(..., method="dpc", execution="distributed")``
        or its ``extra["history"]``.
    ax : matplotlib Axes, optional
        Where to draw; by default a new figure from :mod:`matplotlib.pyplot`.
    **kw
        Passed to the violation line (``color``, ``lw``...).

    Returns
    -------
    matplotlib Axes
        The violation axes (the cost axes is its twin).

    Examples
    --------
    >>> h = [{"round": 0, "violation": 2.0, "cost": 10.0, "decided": 0, "sent": 2, "lost": 0},
    ...      {"round": 1, "violation": 0.0, "cost": 11.0, "decided": 2, "sent": 4, "lost": 1}]
    >>> ax = plot_protocol_history(h)
    >>> ax.get_xlabel()
    'round'
    """
    history = _history(result_or_history)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 3.6))
    rounds = [int(h["round"]) for h in history]
    style = {"color": "tab:red", "lw": 1.2, **kw}
    ax.step(
        rounds,
        [float(h["violation"]) for h in history],
        where="post",
        label="total violation",
        **style,
    )
    ax.set_xlabel("round")
    ax.set_ylabel("total violation", color=style["color"])
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(
        rounds, [float(h["cost"]) for h in history], color="tab:blue", lw=1.2, label="total cost"
    )
    twin.set_ylabel("total cost", color="tab:blue")
    decided = [int(h.get("decided", 0)) for h in history]
    if any(decided):
        first = next(r for r, d in zip(rounds, decided) if d)
        ax.axvline(first, color="0.5", ls=":", lw=0.8)
        ax.text(
            first,
            0.98,
            "first decision ",
            transform=ax.get_xaxis_transform(),
            va="top",
            ha="right",
            fontsize=8,
        )
    last = history[-1]
    ax.set_title(
        f"distributed DPC: {rounds[-1]} rounds, {last.get('sent', 0)} hops sent,"
        f" {last.get('lost', 0)} lost",
        fontsize=10,
    )
    return ax
