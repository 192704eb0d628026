"""Formation slots: where each agent of a team moving in step would be, and the price of leaving it.

A follower must stay within ``pi`` of a partner placed before it at *every*
step. Planned one after the other on their own cheapest paths, the vehicles
of a block formation funnel into the same gaps between obstacles at full
speed, and a follower that must detour around an obstacle its partner did not
meet can neither catch up nor squeeze past the file (measured on the
32-vehicle block of ``benchmarks/bench_dpc_scale.py``: 11 of 32 could not be
placed). Priced by their distance from a slot that moves the whole team in
step along its start-to-goal lines, at a pace the horizon sets, the vehicles
move as a block and keep speed in reserve to catch up after a detour
(:func:`dpcopt.dpc.start.prioritized_start`).
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.dpc.penalties import PenaltyModel

__all__ = ["FORMATION_MARGIN", "FORMATION_PRICE", "formation_slots", "rear_first", "slot_prices"]

FORMATION_PRICE = 1.0
"""Price per step and per cell of distance from an agent's formation slot (:func:`formation_slots`).

Below the hard prices, so an agent still leaves its slot to step around an
obstacle or a vehicle; about one move's cost per step, so that the block
keeps its shape. Measured on the 32-vehicle block of
``benchmarks/bench_dpc_scale.py`` at horizon 100 (total violation left by the
start): 0.88 at 0.3, 0 at 1.0, 0.59 at 3.0.
"""

FORMATION_MARGIN = 0.1
"""Share of the horizon, at the end, that the formation reference leaves free for stragglers."""


def formation_slots(model: PenaltyModel, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Each agent's place in the formation at each step: its start-to-goal line, the team in step.

    Every agent is at the same fraction ``min(t / t_ref, 1)`` of its straight
    line from start to goal, so a team whose goals are its starts translated
    keeps its shape. ``t_ref`` is the horizon less :data:`FORMATION_MARGIN`
    of it (the reference arrives early, stragglers catch up), but no less
    than the longest line's Chebyshev length (a slot never outruns one move
    per step). The longer the horizon, the slower the reference, and the more
    speed a follower has to catch up after a detour.

    Parameters
    ----------
    model : PenaltyModel
        Gives the horizon ``T``.
    starts, goals : (K, 2) int arrays
        The agents' start and goal cells ``(x, y)``.

    Returns
    -------
    (K, T + 1, 2) float array
        The slots, cells ``(x, y)`` off the grid in general.

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(5, 2), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (0, 1), (4, 1))), moves=8)
    >>> slots = formation_slots(penalty_model(s, 10), np.array(s.starts), np.array(s.goals))
    >>> slots[:, :, 0].round(2).tolist()  # t_ref = 10 - 1: both arrive at step 9
    [[0.0, 0.22, 0.44, 0.67, 0.89, 1.11, 1.33, 1.56, 1.78, 2.0, 2.0], [0.0, 0.44, 0.89, 1.33, 1.78, 2.22, 2.67, 3.11, 3.56, 4.0, 4.0]]
    """
    starts = np.asarray(starts, dtype=float)
    goals = np.asarray(goals, dtype=float)
    tau = model.horizon
    span = float(np.abs(goals - starts).max()) if len(starts) else 0.0
    t_ref = max(tau - max(1, math.ceil(FORMATION_MARGIN * tau)), math.ceil(span), 1)
    frac = np.minimum(np.arange(tau + 1) / t_ref, 1.0)[None, :, None]
    return starts[:, None, :] + frac * (goals - starts)[:, None, :]


def slot_prices(model: PenaltyModel, slot: np.ndarray) -> np.ndarray:
    """:data:`FORMATION_PRICE` times each node's distance from ``slot[t]``.

    Parameters
    ----------
    model : PenaltyModel
        Gives the graph's cells and the horizon ``T``.
    slot : (T + 1, 2) float array
        One agent's slots (:func:`formation_slots`).

    Returns
    -------
    (T + 1, N) float array
        Node prices for :func:`dpcopt.paths.cheapest_path`.

    Examples
    --------
    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), moves=4)
    >>> slot_prices(penalty_model(s, 1), np.array([[0.0, 0.0], [2.0, 0.0]])).round(2).tolist()
    [[0.0, 1.0, 2.0], [2.0, 1.0, 0.0]]
    """
    cells = model.graph.cells.astype(float)
    return FORMATION_PRICE * np.hypot(
        cells[None, :, 0] - slot[:, None, 0], cells[None, :, 1] - slot[:, None, 1]
    )


def rear_first(starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Each agent's rank from the rear: how far its start lies along the team's mean motion.

    Used as the key of :func:`dpcopt.dpc.start.priority_order` (smallest
    first) for the formation pass: a breadth-first search of the
    communication graph from the rearmost vehicle, rear neighbours first. The
    vehicles placed last are then the front ones, with nobody placed ahead
    of them to hem them in; placed first, the front ones leave the gaps
    between obstacles to the rear ones, which must follow through them.
    Measured on the 64-vehicle block of ``benchmarks/bench_dpc_scale.py`` at
    horizon 144 (total violation left by the start): 0 rear first, 0.25
    cheapest first, 5.4 front first; at horizon 115: 0 against 4.8.

    Parameters
    ----------
    starts, goals : (K, 2) int arrays
        The agents' start and goal cells ``(x, y)``.

    Returns
    -------
    (K,) float array
        The projection of each start on the mean of ``goals - starts``
        (all zero when the team does not move).

    Examples
    --------
    >>> rear_first(np.array([[0, 0], [2, 0], [4, 0]]), np.array([[6, 0], [8, 0], [10, 0]])).tolist()
    [0.0, 2.0, 4.0]
    """
    starts = np.asarray(starts, dtype=float)
    heading = (np.asarray(goals, dtype=float) - starts).mean(axis=0) if len(starts) else np.zeros(2)
    norm = float(np.hypot(*heading))
    return starts @ (heading / norm) if norm > 0 else np.zeros(len(starts))
