"""Draw refined trajectories (``Result.extra["trajectory"]``) on matplotlib axes.

:func:`dpcopt.plotting.plot_plan` already overlays a trajectory on the grid plan
(``dpcopt solve --plot``); this helper draws the waypoints alone, in the same
agent colours, for notebooks and for plotting over another figure.

Examples
--------
>>> import matplotlib.pyplot as plt
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 1)),))
>>> fig, ax = plt.subplots()
>>> lines = plot_trajectory(ax, s, [[[0, 0], [1.0, 0.5], [2, 1]]])
>>> len(lines), lines[0].get_xydata().tolist()
(1, [[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]])
>>> plt.close(fig)
"""

from __future__ import annotations

from typing import Any

from dpcopt.continuous import as_trajectory
from dpcopt.scenario import Scenario

__all__ = ["plot_trajectory"]


def plot_trajectory(
    ax: Any,
    scenario: Scenario,
    trajectory: Any,
    *,
    markers: bool = True,
    **line_kwargs: Any,
) -> list:
    """Draw each agent's continuous waypoints as a solid polyline; returns the lines.

    ``trajectory``: ``(K, tau + 1, 2)`` in agent order or a mapping name ->
    waypoints. ``markers`` marks the waypoints (the steps); ``line_kwargs``
    go to :meth:`matplotlib.axes.Axes.plot`. The axes are not rescaled or
    inverted: draw the map first (:func:`dpcopt.plotting.plot_scenario`).
    """
    from dpcopt.plotting.colors import agent_colors

    x = as_trajectory(scenario, trajectory)
    colors = agent_colors(scenario.num_agents)
    style = {"lw": 2.2, "zorder": 4, **line_kwargs}
    lines = []
    for k, name in enumerate(scenario.agent_names):
        kw = {"color": colors[k], "label": f"{name} (refined)", **style}
        if markers:
            kw.setdefault("marker", ".")
            kw.setdefault("markersize", 4)
        (line,) = ax.plot(x[k, :, 0], x[k, :, 1], "-", **kw)
        lines.append(line)
    return lines
