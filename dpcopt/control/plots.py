"""Figures of a run: the paper's Figures 2-5 analogues.

- :func:`plot_trajectories` : 2-D paths with obstacles (Figs. 2b and 5b);
- :func:`plot_space_time` : the (x, y, t) view (Figs. 2a and 5a);
- :func:`plot_tracking_error` : tracking error against time, one axis (Figs. 3, 4);
- :func:`summary_figure` / :func:`save_summary` : all of them on one page.

Figures are built with :class:`matplotlib.figure.Figure` (no pyplot, so no
global backend state). Plots use the metric frame with ``y`` upwards.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from dpcopt.control.result import SimulationResult

__all__ = [
    "plot_trajectories",
    "plot_space_time",
    "plot_tracking_error",
    "draw_obstacles",
    "summary_figure",
    "save_summary",
    "AXIS_NAMES",
    "agent_colours",
]

AXIS_NAMES = ("x", "y", "z")


def agent_colours(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def draw_obstacles(ax: Any, result: SimulationResult) -> None:
    """Discs and boxes of the run's obstacles (their x-y footprint) on a 2-D axes."""
    obs = result.config.obstacles
    for c, r in zip(obs.centres, obs.radii):
        ax.add_patch(Circle((c[0], c[1]), r, color="0.35", alpha=0.6, lw=0))
    for lo, hi in zip(obs.box_lo, obs.box_hi):
        ax.add_patch(
            Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], color="0.35", alpha=0.6, lw=0)
        )


def plot_trajectories(ax: Any, result: SimulationResult) -> None:
    """True paths in the x-y plane, the leader's desired path dashed, obstacles grey."""
    cols = agent_colours(result.num_agents)
    lead = result.config.leader
    ax.plot(
        result.desired[:, lead, 0],
        result.desired[:, lead, 1],
        "--",
        color="0.5",
        lw=1,
        label="reference",
    )
    for k, name in enumerate(result.names):
        p = result.position[:, k]
        ax.plot(p[:, 0], p[:, 1], color=cols[k], lw=1.2, label=name)
        ax.plot(p[0, 0], p[0, 1], "o", color=cols[k], ms=4)
        ax.plot(p[-1, 0], p[-1, 1], "s", color=cols[k], ms=4)
    draw_obstacles(ax, result)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize="small", loc="best")
    ax.set_title("trajectories (o start, s end)")


def plot_space_time(ax: Any, result: SimulationResult) -> None:
    """Paths in (x, y, t) on a 3-D axes."""
    cols = agent_colours(result.num_agents)
    lead = result.config.leader
    ax.plot(
        result.desired[:, lead, 0], result.desired[:, lead, 1], result.t, "--", color="0.5", lw=1
    )
    for k, name in enumerate(result.names):
        p = result.position[:, k]
        ax.plot(p[:, 0], p[:, 1], result.t, color=cols[k], lw=1.2, label=name)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("t (s)")
    ax.set_title("space-time view")


def plot_tracking_error(ax: Any, result: SimulationResult, axis: int) -> None:
    """``e_k = desired - true position`` along ``axis`` against time, every agent."""
    cols = agent_colours(result.num_agents)
    err = result.tracking_error()[:, :, axis]
    for k, name in enumerate(result.names):
        ax.plot(result.t, err[:, k], color=cols[k], lw=1.2, label=name)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"tracking error {AXIS_NAMES[axis]} (m)")
    ax.legend(fontsize="small", loc="best")
    ax.set_title(f"tracking error, {AXIS_NAMES[axis]} direction")


def summary_figure(result: SimulationResult) -> Figure:
    """Trajectories, space-time view and tracking error per axis on one figure."""
    d = result.dimension
    fig = Figure(figsize=(11, 4.2 * (1 + (d + 1) // 2)), layout="constrained")
    rows = 1 + (d + 1) // 2
    plot_trajectories(fig.add_subplot(rows, 2, 1), result)
    plot_space_time(fig.add_subplot(rows, 2, 2, projection="3d"), result)
    for a in range(d):
        plot_tracking_error(fig.add_subplot(rows, 2, 3 + a), result, a)
    return fig


def save_summary(result: SimulationResult, path: str | Path, *, dpi: int = 110) -> None:
    """Write :func:`summary_figure` to ``path`` (format from the file extension)."""
    summary_figure(result).savefig(path, dpi=dpi)
