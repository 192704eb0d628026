"""Distributed path consensus (DPC), the paper's planner (section 4.3, eqs. 21-25).

After Bhattacharya, Kumar and Likhachev, "Distributed optimization with
pairwise constraints and its application to multi-robot path planning"
(RSS 2010). Every pairwise constraint (communication range ``pi``, separation
``r``) becomes a soft hinge priced by a weight per pair and per time step;
each agent repeatedly takes its exact best response on its time-expanded
graph (:func:`dpcopt.paths.cheapest_path`) against the others' paths, and the
weights grow where violations remain until the agents agree on a valid plan.
A large-neighbourhood search (or improvement sweeps) then lowers the cost
while keeping the plan valid.

Modules: :mod:`~dpcopt.dpc.penalties` (hinges and best-response prices),
:mod:`~dpcopt.dpc.table` (the team's space-time table of separation hinges),
:mod:`~dpcopt.dpc.weights` (increment rules), :mod:`~dpcopt.dpc.loop`
(iterations and update orders), :mod:`~dpcopt.dpc.start` (starting plans:
prioritized planning), :mod:`~dpcopt.dpc.repair` (neighbourhood repair),
:mod:`~dpcopt.dpc.improve` (improvement sweeps), :mod:`~dpcopt.dpc.lns` (the anytime
large-neighbourhood search), :mod:`~dpcopt.dpc.options` (validated options),
:mod:`~dpcopt.dpc.method` (:func:`solve_dpc`: horizon extension, the outcome),
:mod:`~dpcopt.dpc.history` (convergence records; drawn by
:func:`dpcopt.plotting.plot_history`).
See ``docs/dpc.md`` for the options, their defaults and the measurements
behind them.
"""

from dpcopt.dpc.history import HISTORY_KEYS
from dpcopt.dpc.method import extended_horizon, solve_dpc

__all__ = ["solve_dpc", "extended_horizon", "HISTORY_KEYS"]
