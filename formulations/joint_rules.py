"""The pair rules and state merging of the joint searches (:mod:`formulations.joint`).

Joint states are rows of node indices, one per agent. :class:`PairRules`
checks the contract's rules between two agents over one step, on integer
cell offsets and a precomputed move-pair table (the searches call it on
millions of candidate moves); :func:`distinct` merges equal states.

Examples
--------
>>> distinct(np.array([[1, 2], [1, 2], [0, 2]]), None, 3).tolist()
[2, 0]
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.gridgraph import GridGraph
from dpcopt.scenario import Scenario
from formulations.conflicts import TOLERANCE, segment_distance

__all__ = ["PairRules", "distinct"]


def distinct(
    pos: np.ndarray, code: np.ndarray | None, n_nodes: int, value: np.ndarray | None = None
) -> np.ndarray:
    """Indices of one state per distinct row of ``pos`` (and of ``code``, if given).

    Parameters
    ----------
    pos : numpy.ndarray
        ``(S, K)`` node indices in ``0..n_nodes - 1``.
    code : numpy.ndarray or None
        ``(S, K)`` non-negative integers that also tell states apart (spent costs).
    n_nodes : int
        The number of node indices.
    value : numpy.ndarray, optional
        ``(S,)``: when given, the state of least value is kept of each group.

    Returns
    -------
    numpy.ndarray
        Indices into the rows, one per distinct state, in key order.

    Examples
    --------
    >>> pos = np.array([[1, 2], [1, 2], [0, 2]])
    >>> distinct(pos, None, 3, value=np.array([5.0, 4.0, 1.0])).tolist()
    [2, 1]
    """
    columns = [pos[:, k] for k in range(pos.shape[1])]
    spans = [n_nodes] * pos.shape[1]
    if code is not None:
        columns += [code[:, k] for k in range(code.shape[1])]
        spans += [int(code[:, k].max()) + 1 for k in range(code.shape[1])]
    keys = _packed(columns, spans)
    order = np.lexsort(keys[::-1] if value is None else [value, *keys[::-1]])
    sorted_keys = np.stack([k[order] for k in keys])
    fresh = np.ones(len(order), dtype=bool)
    fresh[1:] = (sorted_keys[:, 1:] != sorted_keys[:, :-1]).any(axis=0)
    return order[fresh]


def _packed(columns: list[np.ndarray], spans: list[int]) -> list[np.ndarray]:
    """Mixed-radix packing of integer columns into as few int64 keys as fit (exact)."""
    keys, current, radix = [], np.zeros(len(columns[0]), dtype=np.int64), 1
    for col, span in zip(columns, spans):
        span = max(span, 1)
        if radix * span >= 2**62:
            keys.append(current)
            current, radix = np.zeros(len(col), dtype=np.int64), 1
        current = current + col.astype(np.int64) * radix
        radix *= span
    keys.append(current)
    return keys


class PairRules:
    """The contract's rules between two agents at one step, on grid nodes.

    Separation ``>= r`` at the step's end and during it (``motion``: the
    straight-line motions, through a table over end offsets and move pairs;
    ``steps``: swaps), and communication ``<= pi(t)`` for linked pairs.

    Parameters
    ----------
    scenario : Scenario
        The scenario (separation, its check, communication windows).
    graph : GridGraph
        The grid graph the nodes index.
    tau : int
        The horizon in steps.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap
    >>> from dpcopt.graph import grid_graph
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),
    ...     Agent("b", (2, 0), (0, 0))), moves=4, separation=1.0, horizon=4)
    >>> rules = PairRules(s, grid_graph(s.grid, 4), 4)
    >>> old, new = np.array([[0, 2], [0, 2]]), np.array([[1, 2], [1, 2]])
    >>> rules.pair_ok(old, new, np.array([[1, 0], [1, 0]]), 1, np.array([1, 2]),
    ...     np.array([3, 0]), 1).tolist()  # b onto a's cell; b waits beside a
    [False, True]
    """

    def __init__(self, scenario: Scenario, graph: GridGraph, tau: int) -> None:
        self.r = float(scenario.separation)
        self.motion = scenario.separation_check == "motion"
        self.limits = scenario.communication_limits(tau)  # (tau + 1, K, K), inf: unlinked
        self.x, self.y = graph.cells[:, 0].astype(np.int32), graph.cells[:, 1].astype(np.int32)
        r_low = self.r - TOLERANCE
        self.min_d2 = r_low * r_low if r_low > 0 else -1.0
        offsets = graph.offsets.astype(float)
        self.m_count = len(offsets)
        # Motion conflicts need the ends within r + 2 sqrt(2) (two moves of length <= sqrt(2)).
        self.reach = int(math.ceil(self.r + 2.0 * math.sqrt(2.0)))
        self.table = None
        if self.r > 0 and self.motion:
            g = np.arange(-self.reach, self.reach + 1)
            e = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).astype(float)
            q = offsets[:, None, :] - offsets[None, :, :]  # (M, M, 2): k's move minus j's
            start = e[:, :, None, None, :] - q[None, None]
            close = segment_distance(start, np.broadcast_to(q, start.shape)) < r_low
            self.table = close.ravel()

    def start_ok(self, cells: np.ndarray) -> bool:
        """Whether ``(K, 2)`` cells at step 0 keep separation and communication.

        Parameters
        ----------
        cells : numpy.ndarray
            One cell ``(x, y)`` per agent.

        Returns
        -------
        bool
            True when every pair is at least ``r`` apart and linked pairs within ``pi(0)``.
        """
        d = np.linalg.norm(cells[:, None, :] - cells[None, :, :], axis=-1).astype(float)
        bad = np.zeros(d.shape, dtype=bool)
        if self.r > 0:
            bad |= d < self.r - TOLERANCE
        bad |= d > self.limits[0] + TOLERANCE
        np.fill_diagonal(bad, False)
        return not bad.any()

    def pair_ok(
        self,
        old: np.ndarray,
        new: np.ndarray,
        moves: np.ndarray,
        k: int,
        node_k: np.ndarray,
        move_k: np.ndarray,
        t: int,
    ) -> np.ndarray:
        """Agent ``k``'s move ``move_k`` to ``node_k`` (at step ``t``) against agents ``< k``.

        Parameters
        ----------
        old : numpy.ndarray or None
            ``(S, K)``: every agent's node at step ``t - 1``; read only by the swap
            rule (``steps`` with ``r > 0``), else it may be None.
        new : numpy.ndarray
            ``(S, >= k)``: the nodes at ``t`` of the agents ``< k`` (moved already).
        moves : numpy.ndarray
            ``(S, >= k)``: the move slots of the agents ``< k`` over the step.
        k : int
            The agent being moved.
        node_k, move_k : numpy.ndarray
            ``(S,)``: its node at ``t`` and its move slot.
        t : int
            The step reached (communication limits of step ``t``).

        Returns
        -------
        numpy.ndarray
            ``(S,)`` bool: the candidate breaks no rule with an agent ``< k``.
        """
        # The candidates left after each agent j: most fail early, so later checks are cheap.
        left = np.arange(len(new), dtype=np.int32)
        w = 2 * self.reach + 1
        for j in range(k):
            nk, nj = node_k[left], new[left, j]
            ex, ey = self.x[nk] - self.x[nj], self.y[nk] - self.y[nj]
            d2 = ex * ex + ey * ey
            ok = np.ones(len(left), dtype=bool)
            pi = self.limits[t, j, k]
            if math.isfinite(pi):
                ok &= d2 <= (pi + TOLERANCE) ** 2
            if self.r > 0:
                ok &= d2 >= self.min_d2
                if self.table is not None:
                    inside = np.flatnonzero(
                        (np.abs(ex) <= self.reach) & (np.abs(ey) <= self.reach) & ok
                    )
                    flat = (
                        ((ex[inside] + self.reach) * w + (ey[inside] + self.reach)) * self.m_count
                        + move_k[left[inside]]
                    ) * self.m_count + moves[left[inside], j]
                    ok[inside[self.table[flat]]] = False
                else:  # steps: a swap is the only conflict during a step
                    ok &= ~((nk == old[left, j]) & (old[left, k] == nj))
            left = left[ok]
        out = np.zeros(len(new), dtype=bool)
        out[left] = True
        return out
