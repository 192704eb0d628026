"""An animated GIF of a run, written with matplotlib's Pillow writer (no external encoder).

Examples
--------
Write ``run.gif`` from a result ``run`` (at most ``frames`` frames at ``fps``)::

    save_animation(run, "run.gif", frames=120, fps=20)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dpcopt.control.plots import agent_colours, draw_obstacles
from dpcopt.control.result import SimulationResult

__all__ = ["save_animation"]


def save_animation(
    result: SimulationResult,
    path: str | Path,
    *,
    frames: int = 120,
    fps: int = 20,
    trail: float = 30.0,
    dpi: int = 72,
) -> int:
    """Write the x-y motion of every agent to a GIF; returns the number of frames.

    Parameters
    ----------
    frames : int
        At most this many frames, evenly spread over the recorded samples.
    trail : float
        Seconds of past path drawn behind each agent.
    """
    if frames < 1 or fps < 1:
        raise ValueError(f"expected frames >= 1 and fps >= 1, got {frames}, {fps}")
    t, pos = result.t, result.position
    idx = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).round().astype(int))
    fig = Figure(figsize=(5.5, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    lead = result.config.leader
    ax.plot(result.desired[:, lead, 0], result.desired[:, lead, 1], "--", color="0.6", lw=1)
    draw_obstacles(ax, result)
    lo, hi = pos[..., :2].min(axis=(0, 1)), pos[..., :2].max(axis=(0, 1))
    pad = 0.05 * float(max(hi - lo)) + 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    cols = agent_colours(result.num_agents)
    dots = [ax.plot([], [], "o", color=c, ms=5, label=n)[0] for c, n in zip(cols, result.names)]
    trails = [ax.plot([], [], "-", color=c, lw=1)[0] for c in cols]
    title = ax.set_title("")
    ax.legend(fontsize="small", loc="upper right")
    fig.tight_layout()  # once: a layout engine would redo it for every frame

    writer = PillowWriter(fps=fps)
    # one draw per frame: FuncAnimation would also redraw after every frame
    with writer.saving(fig, str(path), dpi):
        for i in idx:
            first = int(np.searchsorted(t, t[i] - trail))
            for k in range(result.num_agents):
                dots[k].set_data([pos[i, k, 0]], [pos[i, k, 1]])
                trails[k].set_data(pos[first : i + 1, k, 0], pos[first : i + 1, k, 1])
            title.set_text(f"t = {t[i]:.1f} s")
            writer.grab_frame()
    return len(idx)
