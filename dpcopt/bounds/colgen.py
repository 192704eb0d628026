"""The LP bound by column generation: a path master LP priced by the DP kernel (model layer).

The root of branch-and-cut-and-price MAPF (Lam et al., Computers & OR 2022).
The master LP has one variable per generated path ``p`` of agent ``k``:

    min sum_p c_p x_p   s.t.  sum_{p of k} x_p = 1          (convexity, each agent)
                              sum_p a_rp x_p - s_r <= 1     (coupling rows r, added lazily)
                              x, s >= 0

with ``c_p`` the path's cost under the contract's rule and an artificial
``s_r`` priced ``big`` so that the master is always feasible. Coupling rows
(:mod:`dpcopt.bounds.colgen_rows`) are the arc LP's separation cliques and
communication rows, added only where the master's fractional solution
overloads them. The duals ``pi_r <= 0`` become node and edge penalties
``-pi_r`` of the pricing DP (:func:`dpcopt.paths.cheapest_path`, the kernel DPC
uses) on each agent's time-expanded graph.

**Validity at every iteration** (Lagrangian, Farley/Lasdon): for any
``pi <= 0`` on any subset of the valid rows,

    L(pi) = sum_k min_{path of k} (c_p - sum_r pi_r a_rp) + sum_r pi_r

is at most the cost of every plan (each row's term ``pi_r (a_r x - 1) >= 0`` for
it), hence at most the optimum, and at most the LP value (the same argument
for fractional plans). Each inner minimum is one DP. So the best ``L`` seen is
a bound when the time limit stops the loop; under the ``time`` rule costs are
integers and ``ceil(L)`` is one too. When no path prices below its agent's
convexity dual, no row is violated and no artificial is used, the master is
optimal for the LP with every row: *converged*, and ``L`` equals the master
value, the LP relaxation's value (Dantzig-Wolfe: the flow polytope of a
time-expanded DAG is the convex hull of its paths).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import highspy
import numpy as np
import scipy.sparse as sp

from dpcopt.bounds.colgen_rows import CouplingRows, path_moves
from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph
from dpcopt.paths import cheapest_path
from dpcopt.scenario import Scenario

__all__ = ["ColgenResult", "colgen_bound"]

EPS = 1e-7  # reduced costs below this are zero
SMOOTHING = 0.5  # Wentges' dual smoothing: price at this mix of the best duals and the master's


@dataclass(frozen=True)
class ColgenResult:
    """The column-generation bound and how it was reached.

    Attributes
    ----------
    bound : float
        The best Lagrangian bound seen (rounded up under ``time``): a proved lower
        bound whether or not the loop converged (``inf``: some agent has no path).
    value : float
        The last restricted master's value (some rows and paths only: neither bound
        on the LP value until converged, then it is the LP value).
    converged : bool
        The master is optimal for the full LP: ``value`` is the LP relaxation's value.
    iterations : int
        Pricing rounds.
    columns, rows : int
        Paths generated and coupling rows added.
    dp_calls : int
        Single-agent DPs solved.
    history : tuple of float
        The best bound after each pricing round (non-decreasing).
    skipped : tuple of str
        Constraint kinds left out of the master (the bound ignores them: weaker, valid).

    Raises
    ------
    ValueError
        When ``history`` decreases, or ``bound`` is NaN.

    Examples
    --------
    >>> ColgenResult(7.0, 7.0, True, 3, 5, 2, 9, (4.0, 6.0, 7.0)).bound
    7.0
    >>> ColgenResult(7.0, 7.0, True, 2, 5, 2, 9, (7.0, 6.0))
    Traceback (most recent call last):
    ...
    ValueError: the best-so-far history must be non-decreasing
    """

    bound: float
    value: float
    converged: bool
    iterations: int
    columns: int
    rows: int
    dp_calls: int
    history: tuple[float, ...] = ()
    skipped: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if any(b < a - 1e-9 for a, b in zip(self.history, self.history[1:])):
            raise ValueError("the best-so-far history must be non-decreasing")
        if math.isnan(self.bound):
            raise ValueError("a bound is a number")


class _Master:
    """The restricted master LP in HiGHS, grown by columns and rows (warm re-solves)."""

    def __init__(self, k_count: int, big: float):
        self.h = highspy.Highs()
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("threads", 1)
        self.big = big
        ones = np.ones(k_count)
        self.h.addRows(k_count, ones, ones, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), [])
        self.num_rows = k_count
        self.num_cols = 0
        self.artificial: list[int] = []  # column of each coupling row's artificial

    def add_rows(self, coeffs: sp.csr_matrix) -> np.ndarray:
        """Rows ``coeffs x - s <= 1`` over the existing columns; their row indices."""
        count = coeffs.shape[0]
        if count == 0:
            return np.zeros(0, np.int64)
        inf = highspy.kHighsInf
        self.h.addRows(
            count, np.full(count, -inf), np.ones(count), coeffs.nnz,
            coeffs.indptr[:-1].astype(np.int32), coeffs.indices.astype(np.int32), coeffs.data,
        )  # fmt: skip
        first = self.num_rows
        self.num_rows += count
        rows = np.arange(first, first + count, dtype=np.int32)
        self.h.addCols(
            count, np.full(count, self.big), np.zeros(count), np.full(count, inf), count,
            np.arange(count, dtype=np.int32), rows, -np.ones(count),
        )  # fmt: skip
        self.artificial.extend(range(self.num_cols, self.num_cols + count))
        self.num_cols += count
        return rows.astype(np.int64)

    def add_column(self, cost: float, rows: np.ndarray, values: np.ndarray) -> None:
        """One path column: ``rows`` (convexity included) and their coefficients."""
        self.h.addCol(
            cost, 0.0, highspy.kHighsInf, len(rows), rows.astype(np.int32),
            values.astype(float),
        )  # fmt: skip
        self.num_cols += 1

    def solve(self) -> tuple[float, np.ndarray, np.ndarray]:
        self.h.run()
        sol = self.h.getSolution()
        return (
            float(self.h.getInfo().objective_function_value),
            np.asarray(sol.col_value),
            np.asarray(sol.row_dual),
        )

    def raise_big(self, factor: float) -> None:
        self.big *= factor
        cols = np.array(self.artificial, dtype=np.int32)
        self.h.changeColsCost(len(cols), cols, np.full(len(cols), self.big))


def _path_cost(graph, nodes: np.ndarray, goal: int, rule: str) -> float:
    """The contract's cost of a node path (``time``: steps until the last arrival)."""
    if rule == "time":
        away = np.flatnonzero(nodes != goal)
        return float(away[-1] + 1) if len(away) else 0.0
    return float(graph.move_cost(rule)[path_moves(graph, nodes) % graph.num_moves].sum())


def colgen_bound(
    scenario: Scenario,
    graphs: tuple[TimeExpandedGraph, ...],
    *,
    deadline: Deadline | None = None,
    cliques: tuple[list, list] | None = None,
    communication: bool = True,
    max_iterations: int = 10_000,
    upper: float | None = None,
    paths: np.ndarray | None = None,
    patience: int = 100,
) -> ColgenResult:
    """The LP bound of ``scenario`` at the graphs' horizon, by column generation.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule, separation, communication windows).
    graphs : tuple of TimeExpandedGraph
        Every agent's pruned graph at one horizon (those of :func:`formulations.lp.solve_lp`
        give its LP).
    deadline : Deadline, optional
        Stops the loop; the best Lagrangian bound so far is returned.
    cliques : tuple, optional
        ``(cells, moves)``: the separation cliques (node sets, ``node * M + move`` sets),
        e.g. :func:`formulations.conflicts.cell_clique_rows` and ``move_clique_rows``,
        which make the master the arc LP exactly; default
        :func:`dpcopt.bounds.colgen_rows.builtin_cliques`.
    communication : bool, default True
        Add the communication rows (else they are skipped, and named in ``skipped``).
    max_iterations : int, default 10000
        The most pricing rounds.
    upper : float, optional
        A plan's cost: the loop stops once the bound reaches it.
    paths : numpy.ndarray, optional
        ``(K, tau + 1)`` node ids of a plan at this horizon (e.g. DPC's): its paths
        start the master, which is then feasible without artificials from the first
        round (better duals, fewer rounds).
    patience : int, default 100
        Stop after this many pricing rounds without a better bound (a tailing-off
        loop; the bound so far stands).

    Returns
    -------
    ColgenResult

    Examples
    --------
    Two agents swap the ends of a corridor with one passing place; the LP needs 3
    steps more than both agents alone (one waits in the pocket):

    >>> from dpcopt.scenario import Agent, GridMap
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.from_rows(["@.@", "..."]), moves=4, cost="time",
    ...     separation=1.0, separation_check="steps", horizon=5,
    ...     agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (2, 1), (0, 1))))
    >>> res = colgen_bound(s, time_expanded_graphs(s))
    >>> res.converged, 4.0 <= res.bound <= 7.0
    (True, True)
    """
    run = _Run(scenario, graphs, deadline, cliques, communication, upper)
    return run.loop(max_iterations, paths, patience)


class _Run:
    """One column generation: the master, its paths, the coupling rows, the pricing."""

    def __init__(self, scenario, graphs, deadline, cliques, communication, upper):
        self.s, self.graphs, self.upper = scenario, graphs, upper
        self.deadline = deadline or Deadline(None)
        g = graphs[0].graph
        self.graph, self.tau = g, graphs[0].horizon
        self.n, self.m, self.k_count = g.num_nodes, g.num_moves, len(graphs)
        self.timed = scenario.cost == "time"
        self.rows = CouplingRows(scenario, graphs, cliques, communication)
        self.skipped = self.rows.skipped
        self.col_agent: list[int] = []
        self.col_ids: list[int] = []  # master column of each path
        self.col_nodes: list[np.ndarray] = []
        self.col_moves: list[np.ndarray] = []
        self.seen: set[tuple[int, bytes]] = set()
        big = 2.0 * (self.tau + 1) * (1.0 if self.timed else math.sqrt(2.0)) + 1.0
        self.master = _Master(self.k_count, big)
        self.dp_calls = 0
        # the penalties of the last pricing round (every agent priced against them)
        self.last_node = np.zeros((self.tau + 1, self.n))
        self.last_edge: np.ndarray | None = None

    def add_path(self, k: int, nodes: np.ndarray, duals: np.ndarray | None) -> bool:
        """Add agent ``k``'s path as a column, unless it is there or ``duals`` price it >= 0."""
        key = (k, nodes.tobytes())
        if key in self.seen:
            return False
        moves = path_moves(self.graph, nodes)
        rows, vals = self.rows.path_rows(k, nodes, moves)
        rows, vals = np.concatenate([[k], rows]), np.concatenate([[1.0], vals])
        cost = _path_cost(self.graph, nodes, self.graphs[k].goal, self.s.cost)
        if duals is not None and cost - duals[rows] @ vals >= -EPS * max(1.0, cost):
            return False  # not improving now; it may be later
        self.seen.add(key)
        self.col_ids.append(self.master.num_cols)
        self.master.add_column(cost, rows, vals)
        self.col_agent.append(k)
        self.col_nodes.append(nodes)
        self.col_moves.append(moves)
        return True

    def separate(self, x: np.ndarray) -> int:
        """Add the coupling rows the master's solution ``x`` overloads; how many."""
        ids = np.array(self.col_ids, dtype=np.int64)

        def add_rows(coef: sp.csr_matrix) -> np.ndarray:  # (rows, paths) -> master columns
            shape = (coef.shape[0], self.master.num_cols)
            return self.master.add_rows(
                sp.csr_matrix((coef.data, ids[coef.indices], coef.indptr), shape=shape)
            )

        moves = np.stack(self.col_moves) if self.tau else np.zeros((len(ids), 0), np.int64)
        return self.rows.separate(
            x[ids], np.array(self.col_agent), np.stack(self.col_nodes), moves, add_rows
        )

    def _dirty(self, node: np.ndarray, edge: np.ndarray | None, duals: np.ndarray) -> np.ndarray:
        """The agents whose graphs meet a penalty changed since the last pricing round."""
        changed = node != self.last_node
        if edge is not None or self.last_edge is not None:
            e_new = np.zeros((self.tau, self.m, self.n)) if edge is None else edge
            e_old = np.zeros_like(e_new) if self.last_edge is None else self.last_edge
            changed[1:] |= (e_new != e_old).any(axis=1)  # a move's price: paid arriving
        self.last_node, self.last_edge = node, edge
        dirty = np.array([bool((changed & teg.reach).any()) for teg in self.graphs])
        return dirty | self.rows.comm_changed(duals)

    def row_dual_sum(self, duals: np.ndarray) -> float:
        """``sum_r pi_r b_r`` over the coupling rows (every ``b_r`` is 1), ``pi`` clipped to ``<= 0``."""
        return float(np.minimum(duals[self.k_count : self.master.num_rows], 0.0).sum())

    def _price(self, pi: np.ndarray, duals: np.ndarray, prices: np.ndarray) -> tuple[int, float]:
        """Price every agent at the duals ``pi``; add the paths the master's ``duals`` price < 0.

        Returns how many columns were added and ``L(pi)`` (``-inf`` when the deadline
        stopped the round before every agent was priced).
        """
        node, edge = self.rows.penalties(pi)
        dirty = self._dirty(node, edge, pi)
        added = 0
        for k, teg in enumerate(self.graphs):
            if not dirty[k]:  # no penalty changed in its graph: the same price, path
                continue
            if self.deadline.expired():
                return added, -math.inf
            res = cheapest_path(
                teg, self.s.cost, node_penalty=self.rows.agent_node_penalty(k, node, pi),
                edge_penalty=edge, moves_first=True,
            )  # fmt: skip
            self.dp_calls += 1
            prices[k] = res.cost
            added += self.add_path(k, res.nodes, duals)
        return added, float(prices.sum()) + self.row_dual_sum(pi)

    def loop(self, max_iterations: int, paths: np.ndarray | None, patience: int) -> ColgenResult:
        """Separate, price (at smoothed duals first), repeat; keep the best Lagrangian bound."""
        prices = np.zeros(self.k_count)
        for k, teg in enumerate(self.graphs):
            res = cheapest_path(teg, self.s.cost)
            self.dp_calls += 1
            if not res.found:
                return ColgenResult(
                    math.inf, math.inf, True, 0, 0, 0, self.dp_calls, (), self.skipped
                )
            prices[k] = res.cost
            self.add_path(k, res.nodes, None)
            if paths is not None:
                self.add_path(k, np.asarray(paths[k], dtype=np.int64), None)
        best_raw = float(prices.sum())
        since = 0  # rounds without a better bound
        center = np.zeros(self.k_count)  # the duals of the best bound (Wentges' centre): 0 first
        history: list[float] = []
        value, converged, it = math.nan, False, 0
        while it < max_iterations and not self.deadline.expired():
            value, x, duals = self.master.solve()
            if self.separate(x):
                continue
            it += 1
            tries = [duals]
            if len(center):  # price at the smoothed duals first: fewer rounds, same bound
                smooth = np.zeros_like(duals)
                smooth[: len(center)] = center
                tries.insert(0, SMOOTHING * smooth + (1.0 - SMOOTHING) * duals)
            for pi in tries:
                added, bound = self._price(pi, duals, prices)
                if bound > best_raw:
                    best_raw, center = bound, pi.copy()
                if added or not math.isfinite(bound):
                    break
            since = 0 if not history or self._round(best_raw) > history[-1] else since + 1
            history.append(self._round(best_raw))
            if added == 0 and math.isfinite(bound):  # priced at the master's duals: optimal
                art = np.array(self.master.artificial, dtype=np.int64)
                if len(art) and x[art].max(initial=0.0) > EPS:
                    if self.master.big > 1e7:
                        break  # the LP is infeasible (or nearly): keep the Lagrangian bound
                    self.master.raise_big(10.0)
                    continue
                converged = True
                best_raw = max(best_raw, value)  # the master is the LP: its value is L
                break
            if self.upper is not None and self._round(best_raw) >= self.upper - 1e-9:
                break
            if since >= patience:
                break
        return ColgenResult(
            self._round(best_raw), float(value), converged, it, len(self.col_ids),
            self.master.num_rows - self.k_count, self.dp_calls, tuple(history), self.skipped,
        )  # fmt: skip

    def _round(self, v: float) -> float:
        return float(math.ceil(v - 1e-6)) if self.timed else v
