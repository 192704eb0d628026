"""The solver-neutral linear model: sparse blocks, sizes, and plans in and out.

``min c x  s.t.  A_eq x = b_eq,  A_ub x <= b_ub``, the first ``num_binary``
variables binary (the arcs), the rest continuous in ``[0, 1]`` (occupancies,
implied integral). Built by :func:`formulations.model.build_model`; read by
:mod:`formulations.highs`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import scipy.sparse as sp

from dpcopt.graph import MOVE_OFFSETS

__all__ = ["LinearModel", "INTEGRALITY_TOLERANCE"]

INTEGRALITY_TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class LinearModel:
    """``min c x  s.t.  A_eq x = b_eq,  A_ub x <= b_ub,  x in {0, 1}`` (or ``[0, 1]``).

    Attributes
    ----------
    c : (n,) float array
    a_eq, a_ub : scipy.sparse.csr_matrix
    b_eq, b_ub : float arrays
    num_binary : int
        Variables ``0..num_binary-1`` (the arcs) are binary; the rest (the
        occupancies, implied integral) are continuous in ``[0, 1]``.
    horizon : int
    cost_rule : {"distance", "time"}
    moves : {4, 8}
    agent_offsets : (K + 1,) int array
        Agent ``k``'s arcs are variables ``agent_offsets[k]:agent_offsets[k + 1]``.
    occupancy : scipy.sparse.csr_matrix
        ``(K * (tau + 1) * N, n)``: row ``(k * (tau + 1) + t) * N + v`` selects
        agent ``k``'s occupancy of node ``v`` at step ``t``.
    cells : (N, 2) int array
        The grid graph's cells, to turn occupied nodes into ``(x, y)``.
    move_keys, move_vars : int arrays
        Sorted keys ``((k * tau + t) * N + u) * M + m`` of the move arcs and their variables.
    enter_vars, done_vars : (K, tau + 1) int arrays
        Variable of the enter arc at step ``t`` / of the done-wait into ``D(t)``; -1 if none.
    blocks : mapping
        Rows per block, in the order they are stacked: ``flow`` and
        ``occupancy`` (equalities), then ``cells``, ``moves``,
        ``communication`` and ``budget`` (inequalities; ``budget`` holds the
        cost caps and the total-cost row of a capped model, empty otherwise).
    build_time : float
        Seconds spent building the model.
    binding : bool
        True when cost caps removed part of the horizon-pruned graphs (the
        model then holds only the plans within the caps).

    Raises
    ------
    ValueError
        When ``a_eq`` or ``a_ub`` does not have one column per entry of ``c``, or a
        right-hand side does not have one entry per row.

    Examples
    --------
    One agent crossing a 3-by-1 grid in 2 steps: a source arc and two moves (3 arcs,
    binary), and its 3 occupancies (continuous).

    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> from formulations.model import build_model
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
    >>> m = build_model(s)
    >>> m.num_agents, m.num_variables, m.num_binary, m.num_constraints, dict(m.blocks)["flow"]
    (1, 6, 3, 7, 4)
    """

    c: np.ndarray
    a_eq: sp.csr_matrix
    b_eq: np.ndarray
    a_ub: sp.csr_matrix
    b_ub: np.ndarray
    num_binary: int
    horizon: int
    cost_rule: str
    moves: int
    agent_offsets: np.ndarray
    occupancy: sp.csr_matrix
    cells: np.ndarray
    move_keys: np.ndarray
    move_vars: np.ndarray
    enter_vars: np.ndarray
    done_vars: np.ndarray
    blocks: Mapping[str, int] = field(default_factory=dict)
    build_time: float = 0.0
    binding: bool = False

    def __post_init__(self) -> None:
        n = len(self.c)
        for name in ("a_eq", "a_ub"):
            a = getattr(self, name)
            if a.shape[1] != n:
                raise ValueError(
                    f"{name} has {a.shape[1]} columns, expected {n} (one per variable)"
                )
        if self.a_eq.shape[0] != len(self.b_eq) or self.a_ub.shape[0] != len(self.b_ub):
            raise ValueError("each constraint block needs one right-hand side per row")
        object.__setattr__(self, "blocks", MappingProxyType(dict(self.blocks)))

    @property
    def num_agents(self) -> int:
        return len(self.agent_offsets) - 1

    @property
    def num_variables(self) -> int:
        return len(self.c)

    @property
    def num_constraints(self) -> int:
        return self.a_eq.shape[0] + self.a_ub.shape[0]

    @property
    def num_nonzeros(self) -> int:
        return int(self.a_eq.nnz + self.a_ub.nnz)

    def sizes(self) -> dict[str, object]:
        """Model size for ``Result.extra``.

        Returns
        -------
        dict
            ``variables``, ``constraints`` and ``nonzeros`` (ints), ``rows`` (a copy of
            :attr:`blocks`), ``build_time`` (seconds, rounded to 1e-6) and ``capped``
            (:attr:`binding`).

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from formulations.model import build_model
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
        >>> m = build_model(s)
        >>> size = m.sizes()
        >>> size["variables"], size["constraints"], size["nonzeros"], size["rows"]["occupancy"]
        (6, 7, 12, 3)
        """
        return {
            "variables": self.num_variables,
            "constraints": self.num_constraints,
            "nonzeros": self.num_nonzeros,
            "rows": dict(self.blocks),
            "build_time": round(self.build_time, 6),
            "capped": self.binding,
        }

    def is_integral(self, x: np.ndarray, tol: float = INTEGRALITY_TOLERANCE) -> bool:
        """True when every variable is within ``tol`` of 0 or 1.

        Strictly, within ``tol`` of the nearest integer: bounds are not checked.

        Parameters
        ----------
        x : numpy.ndarray
            A solution, shape ``(num_variables,)``.
        tol : float, default INTEGRALITY_TOLERANCE
            The largest distance to an integer accepted.

        Returns
        -------
        bool
            Whether every entry of ``x`` is integral to ``tol``.

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from formulations.model import build_model
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
        >>> m = build_model(s)
        >>> x = np.ones(m.num_variables)
        >>> m.is_integral(x), m.is_integral(x - 1e-9), m.is_integral(0.5 * x)
        (True, True, False)
        """
        x = np.asarray(x, dtype=float)
        return bool(np.all(np.abs(x - np.round(x)) <= tol))

    def invert(self, x: np.ndarray) -> np.ndarray:
        """The ``(K, tau + 1, 2)`` cells of an integral solution ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            A solution, shape ``(num_variables,)``; each agent's occupancies at a step
            must sum to 1 with one of them 1 (to 1e-4).

        Returns
        -------
        numpy.ndarray
            Int array of shape ``(K, tau + 1, 2)``: the cell ``(x, y)`` of each agent at
            each step.

        Raises
        ------
        ValueError
            If some agent is not at exactly one cell per step.

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from formulations.model import build_model
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
        >>> m = build_model(s)
        >>> m.invert(np.ones(m.num_variables)).tolist()
        [[[0, 0], [1, 0], [2, 0]]]
        """
        n_cells = len(self.cells)
        k, tau = self.num_agents, self.horizon
        occ = (self.occupancy @ np.asarray(x, dtype=float)).reshape(k, tau + 1, n_cells)
        where = occ.argmax(axis=2)
        if not np.allclose(occ.max(axis=2), 1.0, atol=1e-4) or not np.allclose(
            occ.sum(axis=2), 1.0, atol=1e-4
        ):
            raise ValueError("the solution does not place each agent at one cell per step")
        return self.cells[where]

    def start_vector(self, paths: np.ndarray) -> np.ndarray:
        """The 0/1 arc vector of a plan ``(K, tau + 1, 2)``.

        The arcs and occupancies the plan uses are 1 (under ``time``, an agent enters
        its done chain at its last arrival at the goal); :meth:`invert` gives the plan
        back.

        Parameters
        ----------
        paths : numpy.ndarray
            Int array of shape ``(K, tau + 1, 2)``: the cell ``(x, y)`` of each agent at
            each step, in the model's agent order.

        Returns
        -------
        numpy.ndarray
            Float array of shape ``(num_variables,)`` with entries 0 or 1 (a MIP start).

        Raises
        ------
        ValueError
            If ``paths`` has the wrong shape, or a step of the plan is not an arc of the
            model (a blocked cell, an illegal move, or a cell outside an agent's pruned
            or capped graph).

        Examples
        --------
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> from formulations.model import build_model
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)
        >>> m = build_model(s)
        >>> x = m.start_vector(np.array([[(0, 0), (1, 0), (2, 0)]]))
        >>> x.tolist(), float(m.c @ x)
        ([1.0, 1.0, 1.0, 1.0, 1.0, 1.0], 2.0)
        >>> m.start_vector(np.array([[(0, 0), (0, 0), (2, 0)]]))
        Traceback (most recent call last):
        ...
        ValueError: agent 0 step 0 is not an arc of its time-expanded graph
        """
        paths = np.asarray(paths, dtype=np.int64)
        k, tau = self.num_agents, self.horizon
        if paths.shape != (k, tau + 1, 2):
            raise ValueError(f"expected paths of shape {(k, tau + 1, 2)}, got {paths.shape}")
        index = _cell_index(self.cells)
        nodes = index[paths[..., 1], paths[..., 0]] if index.size else np.zeros((k, tau + 1), int)
        if np.any(nodes < 0):
            raise ValueError("the plan visits a blocked cell")
        x = np.zeros(self.num_variables)
        x[self.agent_offsets[:-1]] = 1.0  # the source arcs
        n_cells, m_count = len(self.cells), len(MOVE_OFFSETS[self.moves])
        for a in range(k):
            last = self._last_arrival(nodes[a])
            for t in range(last):
                m = self._move_of(paths[a, t + 1] - paths[a, t])
                key = ((a * tau + t) * n_cells + nodes[a, t]) * m_count + m
                i = np.searchsorted(self.move_keys, key)
                if i >= len(self.move_keys) or self.move_keys[i] != key:
                    raise ValueError(f"agent {a} step {t} is not an arc of its time-expanded graph")
                x[self.move_vars[i]] = 1.0
            if self.cost_rule == "time":
                done = self.done_vars[a, last + 1 :]
                if self.enter_vars[a, last] < 0 or np.any(done < 0):
                    raise ValueError(f"agent {a} cannot be at its goal for good from step {last}")
                x[self.enter_vars[a, last]] = 1.0
                x[done] = 1.0
        steps = np.arange(tau + 1)
        coords = ((np.arange(k)[:, None] * (tau + 1) + steps) * n_cells + nodes).ravel()
        picked = self.occupancy[coords]
        if np.any(np.diff(picked.indptr) != 1):
            raise ValueError("the plan leaves an agent's time-expanded graph")
        x[picked.indices] = 1.0
        return x

    def _move_of(self, step: np.ndarray) -> int:
        for m, off in enumerate(MOVE_OFFSETS[self.moves]):
            if off[0] == step[0] and off[1] == step[1]:
                return m
        raise ValueError(f"a step by {step.tolist()} is not a move")

    def _last_arrival(self, nodes: np.ndarray) -> int:
        """Steps taken by move arcs: all of them under ``distance``, up to the last arrival under ``time``."""
        if self.cost_rule != "time":
            return self.horizon
        away = np.flatnonzero(nodes != nodes[-1])
        return int(away[-1] + 1) if len(away) else 0


def _cell_index(cells: np.ndarray) -> np.ndarray:
    if len(cells) == 0:
        return np.zeros((0, 0), dtype=np.int64)
    index = np.full((cells[:, 1].max() + 1, cells[:, 0].max() + 1), -1, dtype=np.int64)
    index[cells[:, 1], cells[:, 0]] = np.arange(len(cells))
    return index
