"""Figures of a simulation run: the paper's Figures 2-5 analogues.

- :func:`plot_trajectories`: 2-D paths with obstacles (Figs. 2b and 5b);
- :func:`plot_space_time`: the (x, y, t) view (Figs. 2a and 5a);
- :func:`plot_tracking_error`: tracking error against time along one axis (Figs. 3, 4);
- :func:`plot_simulation`: all of them on one figure (``SimulationResult.plot()``).

Plots use the metric frame with ``y`` upwards. The result is duck-typed
(``dpcopt.control.result`` imports this module back for ``.plot()``).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from dpcopt.plotting._figure import Panels, new_axes, new_figure, panel_axes
from dpcopt.plotting.colors import agent_colors


class SimulationLike(Protocol):
    """What the figures read of a :class:`dpcopt.control.result.SimulationResult`.

    A protocol, not an import: that class imports this module for ``.plot()``,
    and an import back would close a cycle.

    Parameters
    ----------
    *args, **kwargs
        Unused: a protocol class cannot be instantiated.

    Attributes
    ----------
    t : numpy.ndarray
        Recorded times (s), ``(n,)``.
    position : numpy.ndarray
        True positions (m), ``(n, K, d)``.
    desired : numpy.ndarray
        Desired positions (m), ``(n, K, d)``.
    names : tuple of str
        The agents.
    config : Any
        Its ``leader`` (index) and ``obstacles``
        (:class:`~dpcopt.control.potential.Obstacles`) are read.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> run.num_agents, run.dimension, run.tracking_error().shape  # what the figures read
    (2, 2, (11, 2, 2))
    """

    t: np.ndarray
    position: np.ndarray
    desired: np.ndarray
    names: tuple[str, ...]
    config: Any

    @property
    def num_agents(self) -> int: ...

    @property
    def dimension(self) -> int: ...

    def tracking_error(self) -> np.ndarray:
        """``desired - position``, ``(n, K, d)`` (m).

        Returns
        -------
        numpy.ndarray
            The tracking error at the recorded times.

        Examples
        --------
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> run = simulate(ControlConfig(names=("a",), position=[[2, 0]],
        ...     desired=Desired(ref, [[0, 0]]), topology=Topology.complete(("a",)),
        ...     duration=1.0, step=0.1))
        >>> run.tracking_error()[0].tolist()
        [[-2.0, 0.0]]
        """
        ...


__all__ = [
    "SimulationLike",
    "plot_trajectories",
    "plot_space_time",
    "plot_tracking_error",
    "plot_obstacles",
    "plot_simulation",
    "AXIS_NAMES",
]

AXIS_NAMES = ("x", "y", "z")


def plot_obstacles(result: SimulationLike, *, ax: Any = None) -> Any:
    """Discs and boxes of the run's obstacles (their x-y footprint); returns the Axes.

    Parameters
    ----------
    result : SimulationLike
        The run; only ``config.obstacles`` is read.
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (one grey patch per obstacle).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> ax = plot_obstacles(run)
    >>> len(ax.patches)
    1
    >>> plt.close(ax.figure)
    """
    from matplotlib.patches import Circle, Rectangle

    ax = new_axes(ax)
    obs = result.config.obstacles
    for c, r in zip(obs.centres, obs.radii):
        ax.add_patch(Circle((c[0], c[1]), r, color="0.35", alpha=0.6, lw=0))
    for lo, hi in zip(obs.box_lo, obs.box_hi):
        ax.add_patch(
            Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], color="0.35", alpha=0.6, lw=0)
        )
    return ax


def plot_trajectories(result: SimulationLike, *, ax: Any = None) -> Any:
    """True paths in the x-y plane, the leader's desired path dashed, obstacles grey.

    Circles mark the starts, squares the ends; the aspect ratio is equal.

    Parameters
    ----------
    result : SimulationLike
        The run.
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> ax = plot_trajectories(run)
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['reference', 'a', 'b']
    >>> plt.close(ax.figure)
    """
    ax = new_axes(ax)
    cols = agent_colors(result.num_agents)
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
    plot_obstacles(result, ax=ax)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize="small", loc="best")
    ax.set_title("trajectories (o start, s end)")
    return ax


def plot_space_time(result: SimulationLike, *, ax: Any = None) -> Any:
    """Paths in (x, y, t) on a 3-D axes (a new one when ``ax`` is None).

    Parameters
    ----------
    result : SimulationLike
        The run.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        A 3-D axes to draw on; None: a new pyplot figure.

    Returns
    -------
    Axes3D
        The axes drawn on (the leader's desired path dashed).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> ax = plot_space_time(run)
    >>> ax.get_zlabel()
    't (s)'
    >>> plt.close(ax.figure)
    """
    ax = new_axes(ax, projection="3d")
    cols = agent_colors(result.num_agents)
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
    return ax


def plot_tracking_error(result: SimulationLike, *, ax: Any = None, axis: int = 0) -> Any:
    """``eps_k = desired - true position`` along ``axis`` (0: x, 1: y, 2: z) against time.

    Parameters
    ----------
    result : SimulationLike
        The run.
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot figure.
    axis : int, default 0
        The coordinate, ``0 <= axis < d``.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (one line per agent).

    Raises
    ------
    ValueError
        When ``axis`` is not a coordinate of the run.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> ax = plot_tracking_error(run, axis=1)
    >>> ax.get_ylabel()
    'tracking error y (m)'
    >>> plt.close(ax.figure)
    >>> plot_tracking_error(run, axis=2)
    Traceback (most recent call last):
    ...
    ValueError: expected an axis in 0..1, got 2
    """
    if not 0 <= axis < result.dimension:
        raise ValueError(f"expected an axis in 0..{result.dimension - 1}, got {axis}")
    ax = new_axes(ax, figsize=(6.4, 4.0))
    cols = agent_colors(result.num_agents)
    err = result.tracking_error()[:, :, axis]
    for k, name in enumerate(result.names):
        ax.plot(result.t, err[:, k], color=cols[k], lw=1.2, label=name)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"tracking error {AXIS_NAMES[axis]} (m)")
    ax.legend(fontsize="small", loc="best")
    ax.set_title(f"tracking error, {AXIS_NAMES[axis]} direction")
    return ax


def plot_simulation(result: SimulationLike, *, ax: Any = None) -> Panels:
    """Trajectories, space-time view and tracking error per axis on one figure.

    Parameters
    ----------
    result : SimulationLike
        The run.
    ax : sequence of matplotlib.axes.Axes, optional
        None (a new pyplot figure) or ``2 + d`` axes, the second one 3-D.

    Returns
    -------
    Panels
        Named ``trajectories``, ``space_time``, ``error_x``, ``error_y``
        (and ``error_z``).

    Raises
    ------
    ValueError
        When ``ax`` holds another number of axes.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.control.potential import Obstacles
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     obstacles=Obstacles.build(2, circles=[((5.0, 5.0), 1.0)]), duration=1.0, step=0.1))
    >>> panels = plot_simulation(run)
    >>> panels.names
    ('trajectories', 'space_time', 'error_x', 'error_y')
    >>> plt.close(panels.figure)
    """
    d = result.dimension
    names = ("trajectories", "space_time", *(f"error_{AXIS_NAMES[a]}" for a in range(d)))
    rows = 1 + (d + 1) // 2

    def make() -> tuple[Any, list[Any]]:
        fig = new_figure(figsize=(11, 4.2 * rows))
        axes = [fig.add_subplot(rows, 2, 1), fig.add_subplot(rows, 2, 2, projection="3d")]
        return fig, axes + [fig.add_subplot(rows, 2, 3 + a) for a in range(d)]

    fig, axes = panel_axes(ax, names, make, what="plot_simulation")
    plot_trajectories(result, ax=axes[0])
    plot_space_time(result, ax=axes[1])
    for a in range(d):
        plot_tracking_error(result, ax=axes[2 + a], axis=a)
    return Panels(fig, axes, names)
