"""The exact optimum of two agents alone: a joint DP on the product of their graphs.

A plan of the whole team, restricted to agents ``k`` and ``l``, is a plan of
the pair that obeys the pair's own constraints (separation between them, the
communication rule of the pair with its schedule). So the pair's optimum
``J*_kl`` bounds ``cost_k + cost_l`` in every team plan from below, and
``Delta_kl = J*_kl - L_k - L_l >= 0`` (``L`` the single-agent optima at the
same horizon) is extra cost the pair must pay (:mod:`dpcopt.bounds.combine`).

The DP runs over the time layers of the two pruned time-expanded graphs
(:func:`dpcopt.graph.time_expanded_graphs`); its states at step ``t`` are
the pairs ``(i, j)`` of nodes kept at ``t`` plus, under the ``time`` rule, a
*done* slot per agent (at the goal for good, free waits: the semantics of
:mod:`dpcopt.paths`, cost = steps until the last arrival). One step is

1. the unconstrained transition, separable: minimise over agent ``l``'s
   moves, then over agent ``k``'s (``2 (M + 1)`` gathers, not ``(M + 1)^2``);
2. an exact recomputation, over every pair of moves, of the states where a
   motion conflict is possible (the agents end the step within
   ``r + 2 sqrt(2)``, a sparse set), with the moves that conflict masked:
   ``motion``: the straight-line motions come closer than ``r``; ``steps``:
   a swap;
3. the constraints at the new step: separation ``>= r``, communication
   ``<= pi(t)`` when the pair is active.

Everything is exact (no relaxation): the kernel equals brute force on tiny
grids (tests/test_bounds_pair.py). States are capped (``max_states`` per
layer); a pair above the cap is skipped and bounds nothing, which is valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dpcopt.deadline import Deadline
from dpcopt.graph import TimeExpandedGraph
from dpcopt.scenario import Scenario

__all__ = ["PairOptimum", "pair_optimum", "MAX_PAIR_STATES", "TOLERANCE"]

TOLERANCE = 1e-9  # the contract's tolerance on distances
MAX_PAIR_STATES = 150_000  # (nodes of k) x (nodes of l) at one step; above: the pair is skipped
_REACH = 2.0 * math.sqrt(2.0)  # the most two moves can change a relative position


@dataclass(frozen=True)
class PairOptimum:
    """``cost``: the pair's optimum (``inf``: no joint plan); ``None`` when skipped (too big).

    Attributes
    ----------
    k, l : int
        The two agents' indices.
    cost : float or None
        The pair's optimal total cost (``inf``: no joint plan), a lower bound on it when
        ``exact`` is False, or ``None`` when the pair was skipped (too many states or
        out of time).
    states : int
        The most joint states at one step (0 when a graph is empty).
    exact : bool, default True
        False when ``cost`` is only a lower bound (the slack cap was reached).

    Raises
    ------
    ValueError
        When ``cost`` is negative or NaN.

    Examples
    --------
    >>> PairOptimum(0, 1, 6.0, 42).exact
    True
    >>> PairOptimum(0, 1, -1.0, 42)
    Traceback (most recent call last):
    ...
    ValueError: a pair optimum is >= 0 or inf, got -1.0
    """

    k: int
    l: int
    cost: float | None
    states: int
    exact: bool = True  # False: ``cost`` is only a lower bound (the slack cap was reached)

    def __post_init__(self) -> None:
        if self.cost is not None and not (self.cost >= 0):
            raise ValueError(f"a pair optimum is >= 0 or inf, got {self.cost!r}")


def _segment_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``min over s in [0, 1] of |p + s q|``: closest approach of straight-line motions."""
    qq = (q * q).sum(axis=-1)
    safe = np.where(qq > 0, qq, 1.0)
    s = np.clip(-(p * q).sum(axis=-1) / safe, 0.0, 1.0)
    s = np.where(qq > 0, s, 0.0)
    return np.linalg.norm(p + s[..., None] * q, axis=-1)


class _Agent:
    """One agent's layers: nodes, positions, and per-move predecessor indices."""

    def __init__(self, teg: TimeExpandedGraph, cost_rule: str) -> None:
        graph = teg.graph
        self.teg, self.goal = teg, teg.goal
        self.timed = cost_rule == "time"
        self.step = graph.move_cost(cost_rule)
        self.offsets = graph.offsets.astype(float)
        self.index = np.full((teg.horizon + 1, graph.num_nodes), -1, dtype=np.int64)
        self.nodes = []
        for t in range(teg.horizon + 1):
            layer = np.flatnonzero(teg.reach[t])
            self.index[t, layer] = np.arange(len(layer))
            self.nodes.append(layer)
        self.cells = graph.cells.astype(float)

    def size(self, t: int) -> int:
        return len(self.nodes[t]) + 1  # + the done slot (always inf under distance)

    def positions(self, t: int) -> np.ndarray:
        """``(size, 2)``: the cells of the layer, then the goal (the done slot)."""
        return np.vstack([self.cells[self.nodes[t]], self.cells[self.goal][None]])

    def options(self, t: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predecessors at ``t`` of every slot at ``t + 1``, per option (moves, then "stay done").

        Returns ``prev`` ``(O, size_{t+1})`` (``size_t`` = the inf sentinel),
        ``cost`` ``(O,)`` and ``disp`` ``(O, 2)``.
        """
        graph = self.teg.graph
        nxt = self.nodes[t + 1]
        sentinel = self.size(t)  # index of the padding slot (inf)
        pred = graph.predecessors[nxt]  # (a', M)
        idx = np.where(pred >= 0, self.index[t][np.where(pred >= 0, pred, 0)], -1)
        idx = np.where(idx >= 0, idx, sentinel)
        m_count = graph.num_moves
        prev = np.full((m_count + 1, len(nxt) + 1), sentinel, dtype=np.int64)
        prev[:m_count, : len(nxt)] = idx.T
        prev[m_count, len(nxt)] = len(self.nodes[t])  # done stays done
        cost = np.append(self.step, 0.0)
        disp = np.vstack([self.offsets, np.zeros((1, 2))])
        return prev, cost, disp

    def closure(self, t: int, values: np.ndarray, axis: int) -> None:
        """Under ``time``: an agent at its goal may be done from now on (free)."""
        if not self.timed:
            return
        g = self.index[t, self.goal]
        if g < 0:
            return
        done = len(self.nodes[t])
        if axis == 0:
            np.minimum(values[done], values[g], out=values[done])
        else:
            np.minimum(values[:, done], values[:, g], out=values[:, done])


def pair_optimum(
    scenario: Scenario,
    graphs: tuple[TimeExpandedGraph, ...],
    k: int,
    l: int,
    *,
    max_states: int = MAX_PAIR_STATES,
    deadline: Deadline | None = None,
    slack: float | None = None,
    alone: tuple[float, float] | None = None,
) -> PairOptimum:
    """The exact optimum of agents ``k`` and ``l`` alone, under the pair's constraints.

    Parameters
    ----------
    scenario : Scenario
        The scenario (cost rule, separation and its check, communication windows).
    graphs : tuple of TimeExpandedGraph
        Every agent's pruned graph at one horizon (the bound holds at that horizon).
    k, l : int
        Two distinct agents.
    max_states : int
        Skip the pair (``cost=None``) when one step has more joint states.
    deadline : Deadline, optional
        Checked at every step; when it runs out the pair is skipped (``cost=None``).
    slack : float, optional
        Search only plans in which each agent costs at most its optimum alone
        (``alone``) plus ``slack``: far smaller graphs. They hold every pair
        plan of extra ``<= slack``, so a result of extra ``<= slack`` is the
        exact optimum; otherwise the optimum's extra exceeds ``slack`` and
        ``alone + slack`` is returned as a bound (``exact=False``).
    alone : (float, float), optional
        The two agents' optima alone at this horizon (required with ``slack``).

    Returns
    -------
    PairOptimum

    Raises
    ------
    ValueError
        If ``k == l``, or ``slack`` is given without ``alone``.

    Examples
    --------
    Two agents swap the ends of a 3-cell corridor: impossible with separation.

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from dpcopt.graph import time_expanded_graphs
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, cost="time", horizon=6, separation=1.0)
    >>> pair_optimum(s, time_expanded_graphs(s), 0, 1).cost
    inf
    >>> s2 = Scenario(grid=GridMap.empty(3, 2), agents=s.agents, moves=4, cost="time",
    ...     horizon=6, separation=1.0, separation_check="steps")
    >>> pair_optimum(s2, time_expanded_graphs(s2), 0, 1).cost  # one steps aside: 2 + 4
    6.0
    """
    if k == l:
        raise ValueError("a pair needs two distinct agents")
    gk, gl = graphs[k], graphs[l]
    if gk.is_empty or gl.is_empty:
        return PairOptimum(k, l, math.inf, 0)
    if slack is not None:
        if alone is None:
            raise ValueError("slack needs the agents' costs alone")
        gk = _capped(gk, scenario.cost, alone[0] + slack)
        gl = _capped(gl, scenario.cost, alone[1] + slack)
    a, b = _Agent(gk, scenario.cost), _Agent(gl, scenario.cost)
    tau = gk.horizon
    sizes = [a.size(t) * b.size(t) for t in range(tau + 1)]
    if max(sizes) > max_states:
        return PairOptimum(k, l, None, max(sizes))
    r = float(scenario.separation)
    pi = scenario.communication_limits(tau)[:, k, l]
    motion = scenario.separation_check == "motion"
    values = np.full((a.size(0), b.size(0)), np.inf)
    values[a.index[0, gk.start], b.index[0, gl.start]] = 0.0
    values = _constrain(values, a.positions(0), b.positions(0), r, pi[0])
    a.closure(0, values, 0)
    b.closure(0, values, 1)
    for t in range(tau):
        if deadline is not None and deadline.expired():
            return PairOptimum(k, l, None, max(sizes))
        values = _step(values, a, b, t, r, motion)
        values = _constrain(values, a.positions(t + 1), b.positions(t + 1), r, pi[t + 1])
        a.closure(t + 1, values, 0)
        b.closure(t + 1, values, 1)
        if not np.isfinite(values).any():
            break
    if not np.isfinite(values).any():
        end = math.inf
    elif scenario.cost == "time":
        end = values[len(a.nodes[tau]), len(b.nodes[tau])]
    else:
        end = values[a.index[tau, gk.goal], b.index[tau, gl.goal]]
    if slack is not None and not (end <= alone[0] + alone[1] + slack + 1e-9):
        return PairOptimum(k, l, alone[0] + alone[1] + slack, max(sizes), exact=False)
    return PairOptimum(k, l, float(end), max(sizes))


def _capped(teg: TimeExpandedGraph, cost_rule: str, cap: float) -> TimeExpandedGraph:
    """The nodes a path of cost ``<= cap`` can use (``time``: ``t + hops(v, goal) <= cap``)."""
    graph = teg.graph
    cap = cap + 1e-7
    if cost_rule == "time":
        hops = graph.hops_from(np.array([teg.goal]))[0]
        t = np.arange(teg.horizon + 1)[:, None]
        reach = teg.reach & (t + hops[None, :] <= cap)
    else:
        ends = graph.lengths_from(np.array([teg.start, teg.goal]))
        reach = teg.reach & ((ends[0] + ends[1]) <= cap)[None, :]
    return TimeExpandedGraph(graph, teg.horizon, teg.start, teg.goal, reach)


def _constrain(values, pos_a, pos_b, r: float, pi: float) -> np.ndarray:
    """Infinite value where the pair breaks separation or communication at this step."""
    if r <= 0 and not math.isfinite(pi):
        return values
    d = np.linalg.norm(pos_a[:, None, :] - pos_b[None, :, :], axis=-1)
    bad = np.zeros(d.shape, dtype=bool)
    if r > 0:
        bad |= d < r - TOLERANCE
    if math.isfinite(pi):
        bad |= d > pi + TOLERANCE
    values[bad] = np.inf
    return values


_TABLES: dict[tuple, np.ndarray] = {}


def _conflict_table(r: float, motion: bool, disp: np.ndarray) -> np.ndarray:
    """``table[ex, ey, o1, o2]``: options ``o1``, ``o2`` conflict during a step ending at offset ``e``.

    ``e`` (agent a minus agent b at the end of the step) is shifted by the
    table's reach; conflicts depend only on ``e`` and the two displacements,
    so they are computed once per rule (both agents share the move set).
    """
    key = (r, motion, disp.tobytes())
    hit = _TABLES.get(key)
    if hit is not None:
        return hit
    reach = int(math.ceil(r + _REACH))
    g = np.arange(-reach, reach + 1)
    e = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).astype(float)  # (W, W, 2)
    da, db = disp[:, None, :], disp[None, :, :]
    q = da - db  # (O, O, 2)
    if motion:
        start = e[:, :, None, None, :] - q[None, None]
        table = _segment_distance(start, np.broadcast_to(q, start.shape)) < r - TOLERANCE
    else:  # steps: only a swap conflicts during a step (the ends are checked at the steps)
        swap = (np.abs(da + db).sum(-1) == 0) & (np.abs(da).sum(-1) > 0)  # (O, O)
        hit_e = np.abs(e[:, :, None, None, :] - da[None, None]).sum(-1) == 0  # (W, W, O, 1)
        table = swap[None, None] & hit_e
    _TABLES[key] = table
    return table


def _step(values: np.ndarray, a: _Agent, b: _Agent, t: int, r: float, motion: bool) -> np.ndarray:
    """Values at ``t + 1`` from values at ``t`` (steps 1 and 2 of the module docstring)."""
    padded = np.full((values.shape[0] + 1, values.shape[1] + 1), np.inf)
    padded[:-1, :-1] = values
    prev_a, cost_a, disp_a = a.options(t)
    prev_b, cost_b, disp_b = b.options(t)
    # 1. separable minimum: first over b's options (columns), then over a's (rows)
    cols = np.min(padded[:, prev_b] + cost_b[None, :, None], axis=1)  # (size_a_t + 1, size_b')
    out = np.min(cols[prev_a] + cost_a[:, None, None], axis=0)  # (size_a', size_b')
    if r <= 0:
        return out
    # 2. exact over move pairs where a conflict during the step is possible
    table = _conflict_table(r, motion, disp_a)
    reach = (table.shape[0] - 1) // 2
    pos_a, pos_b = a.positions(t + 1), b.positions(t + 1)
    rel = (pos_a[:, None, :] - pos_b[None, :, :]).astype(np.int64)
    inside = (np.abs(rel) <= reach).all(axis=-1)
    near_i, near_j = np.nonzero(inside)
    rel_end = rel[near_i, near_j] + reach
    possible = table.any(axis=(2, 3))[rel_end[:, 0], rel_end[:, 1]]
    near_i, near_j, rel_end = near_i[possible], near_j[possible], rel_end[possible]
    if len(near_i) == 0:
        return out
    conflict = table[rel_end[:, 0], rel_end[:, 1]]  # (S, Oa, Ob)
    cand = padded[prev_a[:, near_i][:, None, :], prev_b[:, near_j][None, :, :]]  # (Oa, Ob, S)
    cand = cand + cost_a[:, None, None] + cost_b[None, :, None]
    cand = np.where(np.moveaxis(conflict, 0, -1), np.inf, cand)
    out[near_i, near_j] = cand.min(axis=(0, 1))
    return out
