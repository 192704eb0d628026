"""A Lagrangian bound: DPC's penalties as multipliers, ascended by subgradient steps.

Relax two families of separation rows, each valid for every ``r > 0``:

- *vertex*: ``sum_k occ_k(v, t) <= 1`` (two agents in one cell are 0 apart);
- *swap*: ``sum_k [k moves u -> v at t] + [k moves v -> u at t] <= 1`` (two
  agents swapping cells meet half way, under ``motion`` and ``steps``).

With multipliers ``lam >= 0`` (one per row),

    L(lam) = sum_k min_{path of k} (cost_k + sum of lam over its rows) - sum lam

is at most the cost of every plan that obeys the rows (each row's term is
``lam (activity - 1) <= 0`` for it), hence ``L(lam) <= OPT`` for *every*
``lam >= 0`` (weak duality). The inner minimum is exactly one DP per agent
(:func:`dpcopt.paths.cheapest_path` with node and edge penalties, the
oracle DPC uses). Other constraints (wider separation, communication) are
simply dropped, which only weakens the bound. Under the ``time`` rule costs
are integers, so ``ceil(L)`` is a bound too.

The ascent is projected subgradient with Polyak steps towards an upper bound
(a known plan's cost, else a guess) and a step factor halved after stalls.
Only agents whose graphs meet a changed multiplier are re-solved. The best
``L`` so far is recorded; it never decreases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph
from dpcopt.paths import cheapest_path
from dpcopt.scenario import Scenario

__all__ = ["LagrangeResult", "lagrangian_bound"]


@dataclass(frozen=True)
class LagrangeResult:
    """``best``: the best bound; ``history``: best so far per iteration (non-decreasing).

    Attributes
    ----------
    best : float
        The best Lagrangian bound seen, in the scenario's cost units.
    history : tuple of float
        The best bound so far after each iteration.
    iterations : int
        Subgradient iterations run.
    dp_calls : int
        Single-agent DPs (:func:`dpcopt.paths.cheapest_path`) solved.

    Raises
    ------
    ValueError
        When ``history`` decreases somewhere.

    Examples
    --------
    >>> LagrangeResult(5.0, (4.0, 4.0, 5.0), 3, 6).best
    5.0
    >>> LagrangeResult(5.0, (5.0, 4.0), 2, 4)
    Traceback (most recent call last):
    ...
    ValueError: the best-so-far history must be non-decreasing
    """

    best: float
    history: tuple[float, ...]
    iterations: int
    dp_calls: int

    def __post_init__(self) -> None:
        if any(b > a + 1e-12 for a, b in zip(self.history[1:], self.history)):
            raise ValueError("the best-so-far history must be non-decreasing")


def _arc_moves(graph, nodes: np.ndarray) -> np.ndarray:
    """The move index of each step of a node path (0 = wait)."""
    nb = graph.neighbors[nodes[:-1]]  # (tau, M)
    return np.argmax(nb == nodes[1:, None], axis=1)


def lagrangian_bound(
    scenario: Scenario,
    graphs: tuple[TimeExpandedGraph, ...],
    *,
    deadline: Deadline | None = None,
    max_iterations: int = 300,
    upper: float | None = None,
    patience: int = 40,
) -> LagrangeResult:
    """Ascend ``L(lam)`` (module docstring) and return the best value seen.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule; the rows are relaxed only when ``separation > 0``).
    graphs : tuple of TimeExpandedGraph
        Every agent's pruned graph at one horizon, none empty.
    deadline : Deadline, optional
        Stops the ascent (the best bound so far is returned).
    max_iterations : int
        The most subgradient iterations.
    upper : float, optional
        A plan's cost: the Polyak target, and a stop once the bound meets it.
    patience : int
        Stop after this many iterations without a better bound.

    Returns
    -------
    LagrangeResult

    Examples
    --------
    Two agents must swap the ends of a corridor with one passing place.

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> res = lagrangian_bound(s, time_expanded_graphs(s), upper=7.0)
    >>> 4.0 <= res.best <= 7.0
    True
    """
    graph = graphs[0].graph
    tau = graphs[0].horizon
    n, m_count = graph.num_nodes, graph.num_moves
    k_count = len(graphs)
    timed = scenario.cost == "time"
    rows_on = scenario.separation > 0 and k_count > 1
    lam = np.zeros((tau + 1, n))
    # swap rows: one per (t, v, m) with m in the canonical half of the moves
    opp = np.array(
        [int(np.nonzero((graph.offsets == -graph.offsets[m]).all(1))[0][0]) for m in range(m_count)]
    )
    canon = np.array([m for m in range(1, m_count) if opp[m] > m])
    mu = np.zeros((tau, n, len(canon)))
    pred_c = graph.predecessors[:, canon]  # u for the arc u -> v by move canon
    valid_c = np.broadcast_to(pred_c >= 0, mu.shape)
    costs = np.zeros(k_count)
    paths: list[np.ndarray] = [np.zeros(0, dtype=np.int64)] * k_count
    dirty = np.ones(k_count, dtype=bool)
    history: list[float] = []
    best = -math.inf
    theta, stall, since_best = 1.0, 0, 0
    dp_calls = 0
    target = upper
    for _ in range(max_iterations):
        node_pen = lam if rows_on else None
        edge_pen = None
        if rows_on and mu.any():
            edge_pen = np.zeros((tau, n, m_count))
            edge_pen[:, :, canon] = mu
            u = np.where(pred_c >= 0, pred_c, 0)
            for i, m in enumerate(canon):  # the reverse arc v -> u shares the row
                np.add.at(
                    edge_pen[:, :, opp[m]],
                    (slice(None), u[:, i]),
                    mu[:, :, i] * (pred_c[:, i] >= 0),
                )
        for k in np.flatnonzero(dirty):
            res = cheapest_path(
                graphs[k], scenario.cost, node_penalty=node_pen, edge_penalty=edge_pen
            )
            costs[k], paths[k] = res.cost, res.nodes
            dp_calls += 1
        value = float(costs.sum() - lam.sum() - mu.sum())
        if timed:
            value = math.ceil(value - 1e-6)
        if value > best + 1e-9:
            best, stall, since_best = value, 0, 0
        else:
            stall += 1
            since_best += 1
            if stall >= 10:
                theta, stall = theta / 2.0, 0
        history.append(best)
        if not rows_on or (upper is not None and best >= upper - 1e-6) or since_best >= patience:
            break
        if deadline is not None and deadline.expired():
            break
        # subgradient: row activity - 1, projected where the multiplier is 0 and the row slack
        occ = np.zeros((tau + 1, n))
        use = np.zeros((tau, n, m_count))
        steps = np.arange(tau)
        for k in range(k_count):
            np.add.at(occ, (np.arange(tau + 1), paths[k]), 1.0)
            mv = _arc_moves(graph, paths[k])
            np.add.at(use, (steps, paths[k][1:], mv), 1.0)
        g_lam = occ - 1.0
        u = np.where(pred_c >= 0, pred_c, 0)
        # the reverse arc of (t, v, canon[i]) is (t, u, opp[canon[i]]) with u = pred_c[v, i]
        rev = np.stack([use[:, u[:, i], opp[m]] for i, m in enumerate(canon)], axis=-1)
        g_mu = np.where(valid_c, use[:, :, canon] + rev - 1.0, -1.0)
        g_lam = np.where((lam > 0) | (g_lam > 0), g_lam, 0.0)
        g_mu = np.where((mu > 0) | (g_mu > 0), g_mu, 0.0)
        norm = float((g_lam**2).sum() + (g_mu**2).sum())
        if norm <= 0:  # no row violated and none slack with a multiplier: L is optimal
            break
        if target is None or target <= value:
            target = max(value, 1.0) * 1.05 + 1.0
        step = theta * (target - value) / norm
        new_lam = np.maximum(0.0, lam + step * g_lam)
        new_mu = np.maximum(0.0, mu + step * g_mu)
        changed = new_lam != lam
        # a changed swap row of (t, v): every agent using one of its arcs passes (v, t) or (v, t + 1)
        dmu = (new_mu != mu).any(axis=2)
        changed[1:] |= dmu
        changed[:-1] |= dmu
        lam, mu = new_lam, new_mu
        dirty = np.array([bool((changed & g.reach).any()) for g in graphs])
        if not dirty.any():
            break
    return LagrangeResult(float(best), tuple(history), len(history), dp_calls)
