"""Pictures of scenarios and plans: the map, starts and goals, each agent's path.

Each function draws on ``ax`` or, when it is None, on a new pyplot figure
(shown inline by Jupyter) and returns the Axes. A plan is a solver's result
(anything with ``.paths``), a mapping agent name -> cells, or an array
``(K, tau + 1, 2)``.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.from_rows(["...", ".@.", "..."]), agents=(Agent("a", (0, 0), (2, 2)),))
>>> ax = plot_plan(s, {"a": [(0, 0), (1, 0), (2, 1), (2, 2)]}, step_labels=True)
>>> ax.get_title()
'3x3 map, 1 agent'
>>> import matplotlib.pyplot as plt; plt.close(ax.figure)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dpcopt.errors import PlanError
from dpcopt.plan import Plan
from dpcopt.plotting._figure import new_axes
from dpcopt.plotting.colors import agent_colors
from dpcopt.scenario import Scenario

__all__ = ["plot_map", "plot_scenario", "plot_plan", "plan_title"]


def plot_map(scenario: Scenario, *, ax: Any = None) -> Any:
    """The grid: blocked cells dark, free cells light, cell (x, y) centred on (x, y).

    Parameters
    ----------
    scenario : Scenario
        Its grid is drawn (minor grid lines up to 40 cells a side).
    ax : matplotlib Axes, optional
        Where to draw; None: a new pyplot figure.

    Returns
    -------
    matplotlib Axes
        The axes, ``y`` growing downwards (row order), equal aspect.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", ".@.", "..."]), agents=(Agent("a", (0, 0), (2, 2)),
    ...     Agent("b", (2, 0), (0, 2))))
    >>> ax = plot_map(s)
    >>> [float(v) for v in (*ax.get_xlim(), *ax.get_ylim())]
    [-0.5, 2.5, 2.5, -0.5]
    >>> plt.close(ax.figure)
    """
    ax = new_axes(ax)
    g = scenario.grid
    ax.imshow(
        ~g.free,
        cmap="Greys",
        vmin=0,
        vmax=1.6,
        origin="upper",
        extent=(-0.5, g.width - 0.5, g.height - 0.5, -0.5),
        interpolation="nearest",
    )
    if max(g.width, g.height) <= 40:
        ax.set_xticks(np.arange(-0.5, g.width, 1), minor=True)
        ax.set_yticks(np.arange(-0.5, g.height, 1), minor=True)
        ax.grid(which="minor", color="0.85", linewidth=0.5)
        ax.tick_params(which="minor", length=0)
    ax.set_xlim(-0.5, g.width - 0.5)
    ax.set_ylim(g.height - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (column)")
    ax.set_ylabel("y (row)")
    return ax


def plan_title(scenario: Scenario) -> str:
    """``"name: 8x8 map, 4 agents"`` (no article: "a 8x8 map" reads wrong).

    Parameters
    ----------
    scenario : Scenario
        Its name (left out when empty), grid size and number of agents.

    Returns
    -------
    str
        ``"[name: ]WxH map, K agent[s]"``.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> plan_title(Scenario(grid=GridMap.empty(8, 8), agents=(Agent("a", (0, 0), (1, 1)),), name="x"))
    'x: 8x8 map, 1 agent'
    """
    k = scenario.num_agents
    name = f"{scenario.name}: " if scenario.name else ""
    return (
        f"{name}{scenario.grid.width}x{scenario.grid.height} map, {k} agent{'s' if k != 1 else ''}"
    )


def plot_scenario(scenario: Scenario, *, ax: Any = None, labels: bool | None = None) -> Any:
    """Map, starts (circles), goals (stars) and communication pairs at step 0 (dashed).

    Parameters
    ----------
    scenario : Scenario
        The map, the agents' starts and goals, and the communication pairs
        active at step 0.
    ax : matplotlib Axes, optional
        Where to draw; None: a new pyplot figure.
    labels : bool or None, default None
        Name the agents at their starts; None: when there are at most 12.

    Returns
    -------
    matplotlib Axes
        The axes, titled with :func:`plan_title`.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", ".@.", "..."]), agents=(Agent("a", (0, 0), (2, 2)),
    ...     Agent("b", (2, 0), (0, 2))))
    >>> ax = plot_scenario(s)
    >>> ax.get_title(), [t.get_text() for t in ax.texts]
    ('3x3 map, 2 agents', ['a', 'b'])
    >>> plt.close(ax.figure)
    """
    ax = plot_map(scenario, ax=ax)
    k = scenario.num_agents
    colors = agent_colors(k)
    starts, goals = scenario.starts, scenario.goals
    if scenario.has_communication:
        t0 = {(a, b) for t, a, b, _ in scenario.communication_pairs(0) if t == 0}
        for a, b in sorted(t0):
            ax.plot(*zip(starts[a], starts[b]), ls="--", lw=0.8, color="0.4", zorder=2)
    ax.scatter(starts[:, 0], starts[:, 1], c=colors, marker="o", s=60, edgecolors="k", zorder=4)
    ax.scatter(goals[:, 0], goals[:, 1], c=colors, marker="*", s=140, edgecolors="k", zorder=4)
    if labels if labels is not None else k <= 12:
        for a, (x, y) in zip(scenario.agents, starts):
            ax.annotate(a.name, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8)
    ax.set_title(plan_title(scenario))
    return ax


def plot_plan(
    scenario: Scenario,
    plan: Any,
    *,
    ax: Any = None,
    step_labels: bool = False,
    trajectory: np.ndarray | Sequence | None = None,
    title: str | None = None,
) -> Any:
    """Each agent's path in its own colour over the map, with start and goal markers.

    Parameters
    ----------
    scenario : Scenario
    plan : Result, Plan, mapping or array
        A solver's result (anything with ``.paths``: ``plot_plan(s, r)``), a
        :class:`~dpcopt.plan.Plan`, a mapping agent name -> cells, or an array
        ``(K, tau + 1, 2)`` (read by :meth:`~dpcopt.plan.Plan.from_any`).
    ax : matplotlib Axes, optional
        Where to draw; None: a new pyplot figure.
    step_labels : bool
        Write the step number on every cell of every path.
    trajectory : array_like ``(K, tau + 1, 2)``, optional
        A continuous trajectory (a QP refinement), drawn solid over the
        dotted grid paths.
    title : str, optional
        Default: :func:`plan_title`.

    Returns
    -------
    matplotlib Axes

    Raises
    ------
    PlanError
        (a ``ValueError``) The plan is missing (an infeasible result) or is not
        a plan of the scenario's agents.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.from_rows(["...", ".@.", "..."]), agents=(Agent("a", (0, 0), (2, 2)),
    ...     Agent("b", (2, 0), (0, 2))))
    >>> plan = {"a": [(0, 0), (1, 0), (2, 0)], "b": [(2, 0), (2, 1), (2, 2)]}
    >>> ax = plot_plan(s, plan, title="two agents")
    >>> ax.get_title(), len(ax.lines)
    ('two agents', 2)
    >>> plt.close(ax.figure)
    >>> plot_plan(s, {"a": [(0, 0)]})
    Traceback (most recent call last):
    ...
    dpcopt.errors.PlanError: plan.b: missing path for this agent
    """
    ax = plot_scenario(scenario, ax=ax)
    arr = plan_cells(scenario, plan)
    colors = agent_colors(scenario.num_agents)
    smooth = None if trajectory is None else np.asarray(trajectory, dtype=float)
    rng = np.random.default_rng(0)
    for k, path in enumerate(arr):
        # A small fixed offset per agent keeps overlapping segments visible.
        jitter = rng.uniform(-0.12, 0.12, size=2) if scenario.num_agents > 1 else np.zeros(2)
        xy = path + jitter
        style = ":" if smooth is not None else "-"
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            style,
            color=colors[k],
            lw=1.8,
            zorder=3,
            label=scenario.agents[k].name,
        )
        if smooth is not None:
            ax.plot(smooth[k, :, 0], smooth[k, :, 1], "-", color=colors[k], lw=2.2, zorder=3)
        if step_labels:
            for t, (x, y) in enumerate(xy):
                ax.annotate(
                    str(t),
                    (x, y),
                    fontsize=7,
                    fontweight="bold",
                    color=colors[k],
                    ha="center",
                    va="center",
                    zorder=5,
                    bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.75},
                )
    if scenario.num_agents <= 12:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_title(title or plan_title(scenario))
    return ax


def plan_cells(scenario: Scenario, plan: Any) -> np.ndarray:
    """The plan as a float array ``(K, tau + 1, 2)`` in the scenario's agent order.

    Read by :meth:`dpcopt.plan.Plan.from_any`, the one plan reader.

    Parameters
    ----------
    scenario : Scenario
    plan : Result, Plan, mapping or array
        Anything :meth:`~dpcopt.plan.Plan.from_any` reads (a Result through its
        ``.paths``, duck-typed: this module does not import :mod:`dpcopt.result`).

    Returns
    -------
    (K, tau + 1, 2) float ndarray
        A new array (the figures add offsets to it).

    Raises
    ------
    PlanError
        (a ``ValueError``) A result without a plan, an agent missing or
        unknown, non-integer cells or paths of different lengths.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> plan_cells(s, {"a": [(0, 0), (1, 0)]}).tolist()
    [[[0.0, 0.0], [1.0, 0.0]]]
    """
    if getattr(plan, "paths", ()) is None and not isinstance(plan, (Mapping, np.ndarray)):
        raise PlanError(
            "no plan to draw: paths is None (the result is infeasible or unknown); "
            "plot_scenario(scenario) draws the map alone",
            key="plan",
        )
    return Plan.from_any(scenario, plan, key="plan").array.astype(float)
