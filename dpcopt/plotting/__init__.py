"""Figures and animations (the faces layer), one convention throughout.

Every plot function is ``plot_x(obj, *, ax=None, **kw)``: it draws on ``ax``
or, when ``ax`` is None, on a new figure made through :mod:`matplotlib.pyplot`
(so Jupyter shows it inline), and returns the Axes, or :class:`Panels` when it
draws several. No module here selects a matplotlib backend; the CLI does,
once, when it writes a file. :func:`save_figure` writes any of them.

- plans (:mod:`~dpcopt.plotting.plan`): :func:`plot_map`, :func:`plot_scenario`,
  :func:`plot_plan` (``plot_plan(scenario, result)``, or paths);
- DPC's convergence (:mod:`~dpcopt.plotting.history`): :func:`plot_history`;
- simulation runs (:mod:`~dpcopt.plotting.simulation`): :func:`plot_simulation`
  (``SimulationResult.plot()``), :func:`plot_trajectories`,
  :func:`plot_space_time`, :func:`plot_tracking_error`, :func:`plot_obstacles`;
- stability (:mod:`~dpcopt.plotting.formation`): :func:`plot_stability`
  (``StabilityReport.plot()``), :func:`plot_eigenvalues`, :func:`plot_gain_curve`;
- comparisons (:mod:`~dpcopt.plotting.compare`): :func:`plot_gaps`;
- continuous trajectories (:mod:`~dpcopt.plotting.trajectory`): :func:`plot_trajectory`;
- GIFs (:mod:`~dpcopt.plotting.animation`): :func:`animate_plan`,
  :func:`animate_simulation`;
- :func:`agent_colors`: one colour per agent, the same everywhere.

This package imports the model layer, :mod:`dpcopt.formation`'s kernels and
nothing of the solvers: results are duck-typed (anything with ``.paths``).
"""

from dpcopt.plotting._figure import Panels, save_figure
from dpcopt.plotting.animation import animate_plan, animate_simulation
from dpcopt.plotting.colors import agent_colors
from dpcopt.plotting.compare import plot_gaps
from dpcopt.plotting.formation import plot_eigenvalues, plot_gain_curve, plot_stability
from dpcopt.plotting.history import plot_history
from dpcopt.plotting.plan import plan_title, plot_map, plot_plan, plot_scenario
from dpcopt.plotting.simulation import (
    plot_obstacles,
    plot_simulation,
    plot_space_time,
    plot_tracking_error,
    plot_trajectories,
)
from dpcopt.plotting.trajectory import plot_trajectory

__all__ = [
    "Panels",
    "save_figure",
    "agent_colors",
    "plot_map",
    "plot_scenario",
    "plot_plan",
    "plan_title",
    "plot_history",
    "plot_gaps",
    "plot_trajectory",
    "plot_simulation",
    "plot_trajectories",
    "plot_space_time",
    "plot_tracking_error",
    "plot_obstacles",
    "plot_stability",
    "plot_eigenvalues",
    "plot_gain_curve",
    "animate_plan",
    "animate_simulation",
]
