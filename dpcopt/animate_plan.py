"""Animate a plan: agents moving step by step, communication links, separation discs.

Saved as a GIF with matplotlib's Pillow writer (no external encoder). Each
plan step is shown as ``substeps`` frames interpolated along the straight-line
motion that the ``motion`` separation rule checks, so what the validator
accepts is what the viewer sees.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from dpcopt.plot import _as_array, agent_colors, plot_scenario
from dpcopt.scenario import Scenario

__all__ = ["animate_plan"]


def animate_plan(
    scenario: Scenario,
    paths: Mapping | np.ndarray,
    out: str | Path,
    *,
    substeps: int = 4,
    fps: int = 8,
    title: str | None = None,
) -> Path:
    """Write a GIF of the plan to ``out`` and return its path.

    Active communication pairs are drawn as lines (grey when within range, red
    when broken), and each agent carries a disc of radius ``r / 2``: two discs
    overlap exactly when a pair is closer than the separation distance.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    arr = _as_array(scenario, paths)
    k, steps = arr.shape[0], arr.shape[1] - 1
    s = np.linspace(0.0, 1.0, substeps, endpoint=False)
    if steps > 0:
        frames = arr[:, :-1, None, :] + s[None, None, :, None] * np.diff(arr, axis=1)[:, :, None, :]
        frames = np.concatenate([frames.reshape(k, steps * substeps, 2), arr[:, -1:, :]], axis=1)
    else:
        frames = arr
    times = np.concatenate([np.repeat(np.arange(steps), substeps) + np.tile(s, steps), [steps]])
    limits = scenario.communication_limits(steps)

    ax = plot_scenario(scenario, labels=False)
    fig = ax.figure
    colors = agent_colors(k)
    radius = scenario.separation / 2
    discs = [
        ax.add_patch(Circle(frames[i, 0], max(radius, 0.15), color=colors[i], alpha=0.8, zorder=6))
        for i in range(k)
    ]
    pairs = np.argwhere(np.triu(np.isfinite(limits).any(axis=0), 1))
    links = [ax.plot([], [], lw=1.2, zorder=5)[0] for _ in pairs]
    trails = [ax.plot([], [], lw=1.0, color=colors[i], alpha=0.6, zorder=4)[0] for i in range(k)]
    label = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", fontsize=9, zorder=7)
    base_title = title or ax.get_title()

    def draw(f: int):
        t = int(min(np.floor(times[f] + 1e-9), steps))
        for i, disc in enumerate(discs):
            disc.center = frames[i, f]
            trails[i].set_data(frames[i, : f + 1, 0], frames[i, : f + 1, 1])
        for line, (a, b) in zip(links, pairs):
            pi = limits[t, a, b]
            if not np.isfinite(pi):
                line.set_data([], [])
                continue
            pa, pb = frames[a, f], frames[b, f]
            line.set_data([pa[0], pb[0]], [pa[1], pb[1]])
            line.set_color("0.45" if np.hypot(*(pa - pb)) <= pi + 1e-9 else "red")
        label.set_text(f"t = {times[f]:.2f}")
        ax.set_title(base_title)
        return [*discs, *links, *trails, label]

    anim = FuncAnimation(fig, draw, frames=frames.shape[1], blit=False)
    out = Path(out)
    anim.save(out, writer=PillowWriter(fps=fps))
    return out
