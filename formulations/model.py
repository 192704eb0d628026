"""The exact model: binary flows on every agent's pruned time-expanded graph.

Variables (one block per agent, in agent order) are the arcs of a unit flow:

- a *source* arc into ``(start, 0)``, fixed to 1;
- a *move* arc ``(u, t) -> (v, t + 1)`` for every edge of the pruned graph
  (:func:`dpcopt.graph.time_expanded_graphs`), waits included;
- under the ``time`` rule, a *done* copy ``D(t)`` of the goal per step: an
  *enter* arc ``(goal, t) -> D(t)`` and free *done-wait* arcs
  ``D(t) -> D(t + 1)``. The flow ends at ``D(tau)`` (``time``) or at
  ``(goal, tau)`` (``distance``).

Objective, exactly the contract's cost: ``distance`` prices each move arc at
its Euclidean length (waits free); ``time`` prices every move arc, waits
included, at 1 and the done chain at 0. An agent can enter ``D`` only from
the goal and never leave it, so it pays 1 per step until its *last* arrival:
a wait at the goal before a later departure is charged, as in
:mod:`dpcopt.paths`.

The *occupancy* of cell ``v`` at step ``t`` by agent ``k`` is the flow into
``(v, t)`` (plus the done-wait into ``D(t)`` for the goal); the *moves* at
step ``t`` are the move and done-wait arcs leaving step ``t``. Both are
linear maps of the arcs, kept as sparse matrices; the pairwise rows
(:mod:`formulations.rows`) are written in those coordinates and mapped to
the arcs by one sparse product.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
>>> m = build_model(s)
>>> m.num_agents, m.horizon, m.num_variables, m.blocks["flow"]
(1, 2, 6, 4)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from dpcopt.deadline import Deadline
from dpcopt.graph import (
    GridGraph,
    TimeExpandedGraph,
    default_horizon,
    time_expanded_graphs,
)
from dpcopt.scenario import Scenario
from formulations.linear import LinearModel

__all__ = ["LinearModel", "build_model", "Coordinates"]

SOURCE, MOVE, ENTER, DONE_WAIT = 0, 1, 2, 3


@dataclass
class _Arcs:
    """One agent's arcs, as parallel arrays (``t`` is the step the arc leaves)."""

    kind: np.ndarray
    t: np.ndarray
    tail: np.ndarray  # flow node, -1 for the source arc
    head: np.ndarray
    cell_to: np.ndarray  # grid node occupied at the head (-1 for enter arcs)
    cell_from: np.ndarray  # grid node left (-1 for source and enter arcs)
    move: np.ndarray  # physical move, -1 for source and enter arcs
    cost: np.ndarray
    num_nodes: int
    final: int


def _agent_arcs(teg: TimeExpandedGraph, cost_rule: str, move_ok: np.ndarray | None = None) -> _Arcs:
    graph, tau, goal = teg.graph, teg.horizon, teg.goal
    n = graph.num_nodes
    node_id = np.full((tau + 1, n), -1, dtype=np.int64)
    node_id[teg.reach] = np.arange(int(teg.reach.sum()))
    n_normal = int(teg.reach.sum())
    timed = cost_rule == "time"
    step_cost = graph.move_cost(cost_rule)
    parts = [([SOURCE], [0], [-1], [node_id[0, teg.start]], [teg.start], [-1], [-1], [0.0])]
    for t in range(tau):
        src, dst, m = teg.edges(t)
        if move_ok is not None:
            keep = move_ok[src, m]
            src, dst, m = src[keep], dst[keep], m[keep]
        k = len(src)
        parts.append(
            (
                np.full(k, MOVE), np.full(k, t), node_id[t, src], node_id[t + 1, dst],
                dst, src, m, step_cost[m],
            )
        )  # fmt: skip
    num_nodes, final = n_normal, int(node_id[tau, goal])
    if timed:
        # D(t) from the first step the goal can be reached to tau; entered where (goal, t) exists
        # (a cost cap may remove (goal, t) late in the horizon, never D(t)).
        at_goal = np.flatnonzero(teg.reach[:, goal])
        steps = np.arange(at_goal[0], tau + 1)
        done_id = n_normal + np.arange(len(steps))
        num_nodes, final = n_normal + len(steps), int(done_id[-1])
        e = len(at_goal)
        parts.append(
            (np.full(e, ENTER), at_goal, node_id[at_goal, goal], done_id[at_goal - at_goal[0]],
             np.full(e, -1), np.full(e, -1), np.full(e, -1), np.zeros(e))
        )  # fmt: skip
        w = len(steps) - 1
        parts.append(
            (np.full(w, DONE_WAIT), steps[:-1], done_id[:-1], done_id[1:], np.full(w, goal),
             np.full(w, goal), np.zeros(w, dtype=np.int64), np.zeros(w))
        )  # fmt: skip
    cols = [np.concatenate([np.asarray(p[i]) for p in parts]) for i in range(8)]
    ints = [c.astype(np.int64) for c in cols[:7]]
    return _Arcs(*ints, cost=cols[7].astype(float), num_nodes=num_nodes, final=final)


def _flow_block(arcs: _Arcs) -> tuple[sp.csr_matrix, np.ndarray]:
    """Conservation ``in - out = [node is final]`` and ``source = 1``."""
    n_arcs = len(arcs.kind)
    has_tail = arcs.tail >= 0
    rows = np.concatenate([arcs.head, arcs.tail[has_tail], [arcs.num_nodes]])
    cols = np.concatenate([np.arange(n_arcs), np.flatnonzero(has_tail), [0]])
    vals = np.concatenate([np.ones(n_arcs), -np.ones(int(has_tail.sum())), [1.0]])
    a = sp.csr_matrix((vals, (rows, cols)), shape=(arcs.num_nodes + 1, n_arcs))
    b = np.zeros(arcs.num_nodes + 1)
    b[arcs.final] = 1.0
    b[arcs.num_nodes] = 1.0
    return a, b


def build_model(
    scenario: Scenario,
    horizon: int | None = None,
    *,
    caps: np.ndarray | None = None,
    total: float | None = None,
    deadline: Deadline | None = None,
) -> LinearModel:
    """The exact linear model of ``scenario`` at ``horizon`` (default: the scenario's).

    With ``caps`` (one cost per agent), only the plans in which every agent
    ``k`` costs at most ``caps[k]`` are modelled (:mod:`formulations.budget`),
    and a ``budget`` block of rows ``cost_k <= caps[k]`` is added; with
    ``total``, also the row ``cost <= total``.
    Every agent's graph must be non-empty (check with
    :func:`dpcopt.independent.infeasibility_reason` first).

    Parameters
    ----------
    scenario : Scenario
        The scenario: map, agents, moves, cost rule, separation and communication.
    horizon : int, optional
        The horizon in steps (default: :func:`dpcopt.graph.default_horizon`).
    caps : numpy.ndarray, optional
        Shape ``(K,)``: a cost cap per agent, in the scenario's cost units (1e-7 of
        slack is added to each row).
    total : float, optional
        A cap on the team's total cost (also with 1e-7 of slack).
    deadline : Deadline, optional
        Checked between the build's stages (each takes at most a few seconds on 50
        agents of a 32x32 map): a build of millions of columns cannot otherwise be
        interrupted, and would overrun the method's time limit.

    Returns
    -------
    LinearModel
        The model, its rows by block, its build time, and ``binding`` (whether ``caps``
        removed anything from the horizon-pruned graphs).

    Raises
    ------
    ValueError
        If some agent has no path at this horizon (within its cap, with ``caps``).
    TimeLimitReached
        ``deadline`` ran out between two stages.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
    >>> m = build_model(s)
    >>> m.num_agents, m.horizon, m.num_variables, m.blocks["flow"], m.blocks["budget"]
    (1, 2, 6, 4, 0)
    >>> build_model(s, caps=np.array([2.0]), total=2.0).blocks["budget"]  # one cap, one total
    2
    >>> build_model(s, horizon=1)
    Traceback (most recent call last):
    ...
    ValueError: agent 0 has no path at horizon 1: check infeasibility first
    """
    from formulations.budget import capped_graphs
    from formulations.rows import communication_rows, separation_rows

    start = time.perf_counter()
    tau = default_horizon(scenario) if horizon is None else int(horizon)
    tegs = time_expanded_graphs(scenario, tau)
    move_ok: tuple = (None,) * len(tegs)
    binding = False
    if caps is not None:
        capped = capped_graphs(scenario, tegs, caps)
        tegs, move_ok, binding = capped.graphs, capped.move_ok, capped.binding
    empty = [k for k, teg in enumerate(tegs) if teg.is_empty]
    if empty:
        raise ValueError(
            f"agent {empty[0]} has no path at horizon {tau}: check infeasibility first"
        )
    graph: GridGraph = tegs[0].graph
    check = deadline.check if deadline is not None else (lambda stage="": None)
    agents = []
    for teg, ok in zip(tegs, move_ok):
        check("model building (arcs)")
        agents.append(_agent_arcs(teg, scenario.cost, ok))
    offsets = np.concatenate([[0], np.cumsum([len(a.kind) for a in agents])]).astype(np.int64)
    check("model building (flows)")
    flows = [_flow_block(a) for a in agents]
    check("model building (coordinates)")
    coords, link = _coordinates(agents, offsets, tegs)
    n = coords.occupancy.shape[1]
    n_arcs = int(offsets[-1])
    check("model building (equalities)")
    flow_eq = sp.block_diag([f[0] for f in flows], format="csr")
    a_eq = sp.vstack([sp.hstack([flow_eq, sp.csr_matrix((flow_eq.shape[0], n - n_arcs))]), link])
    b_eq = np.concatenate([*(f[1] for f in flows), np.zeros(link.shape[0])])
    check("model building (separation rows)")
    separation = separation_rows(scenario, tegs, coords)
    check("model building (communication rows)")
    communication = communication_rows(scenario, tegs, coords)
    blocks_ub, rhs_ub = [], []
    blocks = {"flow": flow_eq.shape[0], "occupancy": link.shape[0]}
    for name, (a, b) in (
        *separation.items(),
        ("communication", communication),
        ("budget", _budget_rows(agents, offsets, n, caps, total)),
    ):
        blocks_ub.append(a)
        rhs_ub.append(b)
        blocks[name] = a.shape[0]
    a_ub = sp.vstack([sp.csr_matrix((0, n)), *blocks_ub], format="csr")
    b_ub = np.concatenate([np.zeros(0), *rhs_ub])
    check("model building (lookups)")  # after the stacking of the inequalities
    keys, move_vars, enter_vars, done_vars = _lookups(agents, offsets, graph, tau)
    c = np.zeros(n)
    c[:n_arcs] = np.concatenate([a.cost for a in agents])
    return LinearModel(
        c=c,
        a_eq=a_eq.tocsr(),
        b_eq=b_eq,
        a_ub=a_ub,
        b_ub=b_ub,
        num_binary=n_arcs,
        horizon=tau,
        cost_rule=scenario.cost,
        moves=scenario.moves,
        agent_offsets=offsets,
        occupancy=coords.occupancy,
        cells=np.asarray(graph.cells),
        move_keys=keys,
        move_vars=move_vars,
        enter_vars=enter_vars,
        done_vars=done_vars,
        blocks=blocks,
        build_time=time.perf_counter() - start,
        binding=binding,
    )


def _budget_rows(
    agents: list[_Arcs], offsets: np.ndarray, n: int, caps: np.ndarray | None, total: float | None
) -> tuple[sp.csr_matrix, np.ndarray]:
    """``cost_k <= caps[k]`` for each agent, then ``cost <= total`` (slack 1e-7 for rounding)."""
    k_count = len(agents)
    rows = np.concatenate([np.full(len(a.kind), k) for k, a in enumerate(agents)])
    cost = np.concatenate([a.cost for a in agents])
    cols = np.arange(int(offsets[-1]))
    blocks, rhs = [], []
    if caps is not None:
        blocks.append(sp.csr_matrix((cost, (rows, cols)), shape=(k_count, n)))
        rhs.append(np.asarray(caps, dtype=float) + 1e-7)
    if total is not None:
        blocks.append(
            sp.csr_matrix((cost, (np.zeros(len(cols), dtype=np.int64), cols)), shape=(1, n))
        )
        rhs.append(np.array([float(total) + 1e-7]))
    if not blocks:
        return sp.csr_matrix((0, n)), np.zeros(0)
    return sp.vstack(blocks, format="csr"), np.concatenate(rhs)


@dataclass(frozen=True)
class Coordinates:
    """Sparse maps from the variables to occupancy and move coordinates.

    ``occupancy``: ``(K (tau + 1) N, n)``, row ``(k (tau + 1) + t) N + v``
    selects agent ``k``'s occupancy variable of node ``v`` at step ``t``;
    ``moves``: ``(K tau N M, n)``, row ``((k tau + t) N + u) M + m`` sums the
    arcs of agent ``k`` that make move ``m`` from ``u`` at step ``t``.
    Built by :func:`build_model` (and read by :mod:`formulations.rows`); ``n`` is the
    number of model variables.

    Attributes
    ----------
    occupancy : scipy.sparse.csr_matrix
        Shape ``(K (tau + 1) N, n)``, the occupancy map above.
    moves : scipy.sparse.csr_matrix
        Shape ``(K tau N M, n)``, the move map above.
    num_agents : int
        ``K``.
    horizon : int
        ``tau``, in steps.
    num_nodes : int
        ``N``, the nodes (free cells) of the grid graph.
    num_moves : int
        ``M``, the move slots per node, the wait included.

    Examples
    --------
    One agent, horizon 1, two nodes and two move slots (wait, step), present at node 0
    at step 0 and at node 1 at step 1:

    >>> import scipy.sparse as sp
    >>> occupancy = sp.csr_matrix(([1.0, 1.0], ([0, 3], [0, 1])), shape=(4, 2))
    >>> c = Coordinates(occupancy, sp.csr_matrix((4, 2)), 1, 1, 2, 2)
    >>> c.present.astype(int).tolist()
    [[[1, 0], [0, 1]]]
    """

    occupancy: sp.csr_matrix
    moves: sp.csr_matrix
    num_agents: int
    horizon: int
    num_nodes: int
    num_moves: int

    @property
    def present(self) -> np.ndarray:
        """``(K, tau + 1, N)`` bool: where each agent has an occupancy variable."""
        shape = (self.num_agents, self.horizon + 1, self.num_nodes)
        return (self.occupancy.getnnz(axis=1) > 0).reshape(shape)


def _coordinates(
    agents: list[_Arcs], offsets: np.ndarray, tegs: tuple[TimeExpandedGraph, ...]
) -> tuple[Coordinates, sp.csr_matrix]:
    """Occupancy variables (one per agent and node of its graph), and the rows defining them.

    Occupancy is implied integral by the binary arcs, so it is continuous;
    rows on it are much sparser than on the arcs (one term per cell, not one
    per arriving arc).
    """
    graph, tau = tegs[0].graph, tegs[0].horizon
    n_cells, m_count, k_count = graph.num_nodes, graph.num_moves, len(agents)
    n_arcs = int(offsets[-1])
    arc_rows, arc_cols, mv_rows, mv_cols = [], [], [], []
    for k, a in enumerate(agents):
        var = offsets[k] + np.arange(len(a.kind))
        present = a.cell_to >= 0
        t_head = np.where(a.kind == SOURCE, 0, a.t + 1)
        arc_rows.append((k * (tau + 1) + t_head[present]) * n_cells + a.cell_to[present])
        arc_cols.append(var[present])
        moving = a.move >= 0
        mv_rows.append(
            ((k * tau + a.t[moving]) * n_cells + a.cell_from[moving]) * m_count + a.move[moving]
        )
        mv_cols.append(var[moving])
    size = k_count * (tau + 1) * n_cells
    # One occupancy variable per (agent, step, node) that some arc arrives at.
    occ_coord = np.unique(np.concatenate(arc_rows))
    n_occ = len(occ_coord)
    n = n_arcs + n_occ
    coord_var = np.full(size, -1, dtype=np.int64)
    coord_var[occ_coord] = n_arcs + np.arange(n_occ)
    arc_coord, arc_var = np.concatenate(arc_rows), np.concatenate(arc_cols)
    # y_j - sum of the arcs arriving at its (t, v) = 0
    link = sp.csr_matrix(
        (
            np.concatenate([np.ones(n_occ), -np.ones(len(arc_var))]),
            (
                np.concatenate([np.arange(n_occ), coord_var[arc_coord] - n_arcs]),
                np.concatenate([coord_var[occ_coord], arc_var]),
            ),
        ),
        shape=(n_occ, n),
    )
    occupancy = sp.csr_matrix((np.ones(n_occ), (occ_coord, coord_var[occ_coord])), shape=(size, n))
    mv_r, mv_c = np.concatenate(mv_rows), np.concatenate(mv_cols)
    moves = sp.csr_matrix(
        (np.ones(len(mv_r)), (mv_r, mv_c)), shape=(k_count * tau * n_cells * m_count, n)
    )
    return Coordinates(occupancy, moves, k_count, tau, n_cells, m_count), link


def _lookups(agents: list[_Arcs], offsets: np.ndarray, graph: GridGraph, tau: int):
    n_cells, m_count = graph.num_nodes, graph.num_moves
    keys, move_vars = [], []
    enter_vars = np.full((len(agents), tau + 1), -1, dtype=np.int64)
    done_vars = np.full((len(agents), tau + 1), -1, dtype=np.int64)
    for k, a in enumerate(agents):
        var = offsets[k] + np.arange(len(a.kind))
        mv = a.kind == MOVE
        keys.append(((k * tau + a.t[mv]) * n_cells + a.cell_from[mv]) * m_count + a.move[mv])
        move_vars.append(var[mv])
        en = a.kind == ENTER
        enter_vars[k, a.t[en]] = var[en]
        dw = a.kind == DONE_WAIT
        done_vars[k, a.t[dw] + 1] = var[dw]
    keys_all, vars_all = np.concatenate(keys), np.concatenate(move_vars)
    order = np.argsort(keys_all, kind="stable")
    return keys_all[order], vars_all[order], enter_vars, done_vars
