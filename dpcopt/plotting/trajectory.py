"""Draw refined trajectories (:attr:`dpcopt.result.Result.trajectory`) on matplotlib axes.

``plot_plan`` already overlays a trajectory on the grid plan (``dpcopt solve
--plot``); :func:`plot_trajectory` draws the waypoints alone, in the same
agent colours, for notebooks and for plotting over another figure.

Examples
--------
>>> import matplotlib.pyplot as plt
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 2), agents=(Agent("a", (0, 0), (2, 1)),))
>>> ax = plot_trajectory(s, [[[0, 0], [1.0, 0.5], [2, 1]]])
>>> ax.lines[0].get_xydata().tolist()
[[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]]
>>> plt.close(ax.figure)
"""

from __future__ import annotations

from typing import Any

from dpcopt.continuous import as_trajectory
from dpcopt.scenario import Scenario

__all__ = ["plot_trajectory"]


def plot_trajectory(
    scenario: Scenario,
    trajectory: Any,
    *,
    ax: Any = None,
    markers: bool = True,
    **line_kwargs: Any,
) -> Any:
    """Draw each agent's continuous waypoints as a solid polyline; returns the Axes.

    Parameters
    ----------
    scenario : Scenario
    trajectory : (K, tau + 1, 2) array-like, mapping name -> waypoints, or a Result
        A Result (anything with a ``trajectory`` attribute) is read through it.
    ax : matplotlib Axes, optional
        Default: a new figure through :mod:`matplotlib.pyplot`. The axes are
        not rescaled or inverted: draw the map first (``plot_scenario``).
    markers : bool
        Mark the waypoints (the steps).
    **line_kwargs
        Passed to :meth:`matplotlib.axes.Axes.plot`.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on, one line per agent labelled ``"<name> (refined)"``.

    Raises
    ------
    ValueError
        A result without a trajectory, or a trajectory of the wrong shape.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> ax = plot_trajectory(s, {"a": [(0.0, 0.0), (0.9, 0.1), (2.0, 0.0)]}, markers=False)
    >>> ax.lines[0].get_label(), ax.lines[0].get_xdata().tolist()
    ('a (refined)', [0.0, 0.9, 2.0])
    >>> plt.close(ax.figure)
    """
    from dpcopt.plotting.colors import agent_colors

    if hasattr(trajectory, "trajectory") and not hasattr(trajectory, "keys"):
        trajectory = trajectory.trajectory
        if trajectory is None:
            raise ValueError("the result holds no trajectory (only continuous methods have one)")
    x = as_trajectory(scenario, trajectory)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    colors = agent_colors(scenario.num_agents)
    style = {"lw": 2.2, "zorder": 4, **line_kwargs}
    for k, name in enumerate(scenario.agent_names):
        kw = {"color": colors[k], "label": f"{name} (refined)", **style}
        if markers:
            kw.setdefault("marker", ".")
            kw.setdefault("markersize", 4)
        ax.plot(x[k, :, 0], x[k, :, 1], "-", **kw)
    return ax
