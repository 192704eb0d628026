"""Animated GIFs of a plan (agents moving step by step) and of a simulation run.

Both draw the static picture once, then per frame only move the artists that
change (blitting onto a copy of the background) and hand the pixels to
Pillow, which matplotlib already depends on: no external encoder, no redraw of
the map, the axes and their layout per frame. A progress bar (tqdm, on stderr)
shows the frames when ``progress`` is true.

A plan step is shown as ``substeps`` frames interpolated along the
straight-line motion that the ``motion`` separation rule checks, so what the
validator accepts is what the viewer sees.

Examples
--------
>>> import os, tempfile
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 1)),))
>>> out = animate_plan(s, {"a": [(0, 0), (1, 0), (2, 1)]}, os.path.join(tempfile.mkdtemp(), "a.gif"))
>>> out.suffix, out.stat().st_size > 0
('.gif', True)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dpcopt.plotting.colors import agent_colors
from dpcopt.plotting.plan import plan_cells, plot_scenario
from dpcopt.plotting.simulation import SimulationLike, plot_obstacles
from dpcopt.scenario import Scenario

__all__ = ["animate_plan", "animate_simulation"]


def _canvas_figure(figsize: tuple[float, float], dpi: float) -> Any:
    """A figure outside pyplot (nothing to show inline) on an Agg canvas, whatever the backend."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _write_gif(
    fig: Any,
    animated: Sequence[Any],
    update: Callable[[int], None],
    frames: int,
    path: str | Path,
    *,
    fps: int,
    progress: bool,
    desc: str,
) -> Path:
    """Draw the background once, then blit ``animated`` for each frame; save as a GIF."""
    from PIL import Image
    from tqdm import tqdm

    for artist in animated:
        artist.set_animated(True)  # left out of the background draw
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    width, height = canvas.get_width_height()
    images = []
    # disable=None: a bar only on a terminal, so logs and pipes stay clean
    bar = tqdm(
        range(frames), desc=desc, unit="frame", disable=None if progress else True, leave=False
    )
    for f in bar:
        update(f)
        canvas.restore_region(background)
        for artist in animated:
            fig.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        images.append(
            Image.frombuffer("RGBA", (width, height), rgba.tobytes(), "raw", "RGBA", 0, 1)
        )
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def animate_plan(
    scenario: Scenario,
    plan: Any,
    path: str | Path,
    *,
    substeps: int = 4,
    fps: int = 8,
    title: str | None = None,
    progress: bool = False,
) -> Path:
    """Write a GIF of the plan to ``path`` and return its path.

    Active communication pairs are drawn as lines (grey when within range,
    red when broken), and each agent carries a disc of radius ``r / 2``: two
    discs overlap exactly when a pair is closer than the separation distance.

    Parameters
    ----------
    scenario : Scenario
    plan : Result, mapping or array
        As for :func:`dpcopt.plotting.plot_plan`.
    path : str or Path
        The GIF to write.
    substeps : int
        Frames per plan step.
    fps : int
        Frames per second.
    title : str, optional
        Default: the scenario's title.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    Path
        ``path``, written.

    Raises
    ------
    ValueError
        ``substeps`` or ``fps`` below 1, or a missing or malformed plan.

    Examples
    --------
    The module's example writes a GIF; the options are checked before any drawing:

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> animate_plan(s, {"a": [(0, 0), (1, 0)]}, "a.gif", fps=0)
    Traceback (most recent call last):
    ...
    ValueError: expected substeps >= 1 and fps >= 1, got 4, 0
    """
    from matplotlib.patches import Circle

    if substeps < 1 or fps < 1:
        raise ValueError(f"expected substeps >= 1 and fps >= 1, got {substeps}, {fps}")
    arr = plan_cells(scenario, plan)
    k, steps = arr.shape[0], arr.shape[1] - 1
    s = np.linspace(0.0, 1.0, substeps, endpoint=False)
    if steps > 0:
        frames = arr[:, :-1, None, :] + s[None, None, :, None] * np.diff(arr, axis=1)[:, :, None, :]
        frames = np.concatenate([frames.reshape(k, steps * substeps, 2), arr[:, -1:, :]], axis=1)
    else:
        frames = arr
    times = np.concatenate([np.repeat(np.arange(steps), substeps) + np.tile(s, steps), [steps]])
    limits = scenario.communication_limits(steps)

    fig = _canvas_figure((6.4, 6.4), 100)
    ax = plot_scenario(scenario, ax=fig.add_subplot(), labels=False)
    if title:
        ax.set_title(title)
    fig.tight_layout()  # once: a layout engine would redo it for every frame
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

    def update(f: int) -> None:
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

    # back to front, as the zorders say
    animated = [*trails, *links, *discs, label]
    return _write_gif(
        fig, animated, update, frames.shape[1], path, fps=fps, progress=progress, desc="animate"
    )


def animate_simulation(
    result: SimulationLike,
    path: str | Path,
    *,
    frames: int = 120,
    fps: int = 20,
    trail: float = 30.0,
    dpi: int = 72,
    progress: bool = False,
) -> Path:
    """Write the x-y motion of every agent of a simulation run to a GIF; returns its path.

    Parameters
    ----------
    result : SimulationLike
        The run (positions, the leader's desired path, obstacles).
    path : str or Path
        The GIF to write.
    frames : int
        At most this many frames, evenly spread over the recorded samples.
    fps : int
        Frames per second.
    trail : float
        Seconds of past path drawn behind each agent.
    dpi : int
        Resolution of the frames (the figure is 5.5 x 5.5 inches).
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    Path
        ``path``, written.

    Raises
    ------
    ValueError
        ``frames`` or ``fps`` below 1.

    Examples
    --------
    >>> import os, tempfile
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a",), position=[[2, 0]], desired=Desired(ref, [[0, 0]]),
    ...     topology=Topology.complete(("a",)), duration=1.0, step=0.1))
    >>> out = animate_simulation(run, os.path.join(tempfile.mkdtemp(), "run.gif"), frames=3, dpi=30)
    >>> out.name
    'run.gif'
    """
    if frames < 1 or fps < 1:
        raise ValueError(f"expected frames >= 1 and fps >= 1, got {frames}, {fps}")
    t, pos = result.t, result.position
    idx = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).round().astype(int))
    fig = _canvas_figure((5.5, 5.5), dpi)
    ax = fig.add_subplot()
    lead = result.config.leader
    ax.plot(result.desired[:, lead, 0], result.desired[:, lead, 1], "--", color="0.6", lw=1)
    plot_obstacles(result, ax=ax)
    lo, hi = pos[..., :2].min(axis=(0, 1)), pos[..., :2].max(axis=(0, 1))
    pad = 0.05 * float(max(hi - lo)) + 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    cols = agent_colors(result.num_agents)
    dots = [ax.plot([], [], "o", color=c, ms=5, label=n)[0] for c, n in zip(cols, result.names)]
    trails = [ax.plot([], [], "-", color=c, lw=1)[0] for c in cols]
    ax.legend(fontsize="small", loc="upper right")
    # the time goes in a text artist inside the axes: a changing title would need a redraw
    clock = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", fontsize=9)
    fig.tight_layout()

    def update(f: int) -> None:
        i = idx[f]
        first = int(np.searchsorted(t, t[i] - trail))
        for k in range(result.num_agents):
            dots[k].set_data([pos[i, k, 0]], [pos[i, k, 1]])
            trails[k].set_data(pos[first : i + 1, k, 0], pos[first : i + 1, k, 1])
        clock.set_text(f"t = {t[i]:.1f} s")

    return _write_gif(
        fig,
        [*trails, *dots, clock],
        update,
        len(idx),
        path,
        fps=fps,
        progress=progress,
        desc="animate",
    )
