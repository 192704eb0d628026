"""The problem model: a grid map, agents, and pairwise constraints.

A :class:`Scenario` is a value: a frozen dataclass, validated when it is
constructed, whose arrays are read-only. Files are read by
:func:`dpcopt.loading.load_scenario`; this module knows nothing of files.

Conventions (``shared/spec/SCENARIO.md``): a cell is ``(x, y)`` = (column,
row), ``(0, 0)`` top-left; a path is ``horizon + 1`` cells, ``t = 0..horizon``.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(4, 3), agents=(Agent("a", (0, 0), (3, 2)),))
>>> s.num_agents, s.grid.width, s.grid.height, s.moves, s.cost
(1, 4, 3, 8, 'distance')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

from dpcopt.errors import ScenarioError
from dpcopt.gridmap import BLOCKED_CHARS, FREE_CHARS, Cell, GridMap

__all__ = [
    "Cell",
    "CostRule",
    "SeparationCheck",
    "GridMap",
    "Agent",
    "CommunicationWindow",
    "Scenario",
    "FREE_CHARS",
    "as_cell",
    "BLOCKED_CHARS",
    "check_horizon",
]

CostRule = Literal["distance", "time"]
SeparationCheck = Literal["motion", "steps"]
Pair = tuple[int, int]
"""Two agent indices ``(k, l)`` with ``k < l``."""

COST_RULES = ("distance", "time")
SEPARATION_CHECKS = ("motion", "steps")
MOVES = (4, 8)
# Limits that keep a typo from hanging the machine (a time-expanded graph has
# cells x steps nodes per agent), far beyond any instance the planners solve.
MAX_HORIZON = 10_000
MAX_CELLS = 4_000_000


@dataclass(frozen=True)
class Agent:
    """A vehicle with a name, a start cell and a goal cell.

    Attributes
    ----------
    name : str
        Unique within a scenario (checked by :class:`Scenario`, not here).
    start, goal : (int, int)
        Cells ``(x, y)``; lists and integer arrays are converted to tuples of int.

    Raises
    ------
    ScenarioError
        If ``start`` or ``goal`` is not two integers (key ``start`` / ``goal``).

    Examples
    --------
    >>> Agent("a", [0, 1], (2, 3))
    Agent(name='a', start=(0, 1), goal=(2, 3))
    """

    name: str
    start: Cell
    goal: Cell

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", as_cell(self.start, "start"))
        object.__setattr__(self, "goal", as_cell(self.goal, "goal"))


def as_cell(value: Any, key: str) -> Cell:
    """Check and convert a cell given as two integers.

    Parameters
    ----------
    value : object
        A list, tuple or array of exactly two integers (not bools).
    key : str
        The key to name in the error message.

    Returns
    -------
    (int, int)
        ``(x, y)`` as Python ints.

    Raises
    ------
    ScenarioError
        If ``value`` is not two integers.

    Examples
    --------
    >>> as_cell([3, 4], "start")
    (3, 4)
    >>> as_cell([3.0, 4], "start")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: start: expected a cell [x, y] of two integers (got [3.0, 4])
    """
    if (
        isinstance(value, (list, tuple, np.ndarray))
        and len(value) == 2
        and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in value)
    ):
        return (int(value[0]), int(value[1]))
    raise ScenarioError("expected a cell [x, y] of two integers", key=key, value=value)


@dataclass(frozen=True)
class CommunicationWindow:
    """Pairs that must stay within ``distance`` during steps ``first..last``.

    ``last`` is inclusive. ``None`` means "until the horizon", which is how a
    scenario without a schedule (plain ``pairs``) is represented.

    Attributes
    ----------
    first : int
        First step of the window.
    last : int or None
        Last step (inclusive), or ``None`` for "until the horizon".
    pairs : tuple of (int, int)
        Agent index pairs ``(k, l)`` that must stay within ``distance``.
    distance : float
        ``pi``, in cells (Euclidean); checked ``> 0`` by :class:`Scenario`.

    Examples
    --------
    >>> w = CommunicationWindow(first=2, last=4, pairs=((0, 1),), distance=3.0)
    >>> [t for t in range(6) if w.active(t)]
    [2, 3, 4]
    """

    first: int
    last: int | None
    pairs: tuple[Pair, ...]
    distance: float

    def active(self, t: int) -> bool:
        """Whether the window applies at step ``t``.

        Parameters
        ----------
        t : int
            A step.

        Returns
        -------
        bool
            ``first <= t <= last`` (no upper bound when ``last`` is None).

        Examples
        --------
        >>> CommunicationWindow(1, None, (), 1.0).active(1000)
        True
        """
        return self.first <= t and (self.last is None or t <= self.last)


@dataclass(frozen=True)
class Scenario:
    """A multi-agent planning problem (SCENARIO.md).

    Parameters
    ----------
    grid : GridMap
    agents : tuple of Agent
    moves : {4, 8}
        Grid neighbourhood; diagonals need both orthogonal neighbours free.
    cost : {"distance", "time"}
        ``distance``: Euclidean length travelled (eq. 4); ``time``: MAPF sum
        of costs (each agent pays 1 per step until its last arrival).
    horizon : int or None
        ``tau``; ``None`` lets the planner choose (see
        :func:`dpcopt.graph.default_horizon`).
    separation : float
        ``r``; 0 means no separation constraint.
    separation_check : {"motion", "steps"}
        ``motion`` (default): separation along the straight-line motion
        between steps; ``steps``: at the steps only, plus no two agents
        swapping cells (SCENARIO.md).
    communication : tuple of CommunicationWindow
        Empty: no communication constraint.
    control : mapping or None
        The raw ``control:`` section, validated by :mod:`dpcopt.control`;
        stored as a read-only mapping, ignored by ``==``.
    name : str, default ""
        A label for reports.
    source : str or None
        Where the scenario came from (a file path), if anywhere.
    files : tuple of str
        Every file the scenario was read from (itself, its map, its ``.scen``),
        so that the CLI never writes over one of them; ignored by ``==``.

    Raises
    ------
    ScenarioError
        For a bad option, agent or communication window, naming the scenario
        key (``moves``, ``agents[1].goal``, ``constraints.communication``, ...).

    Examples
    --------
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),), moves=4)
    >>> s.num_agents, s.horizon, s.agent_names
    (1, None, ('a',))
    >>> Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (5, 5)),))
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: agents[0].goal: off the 3x3 map (got [5, 5])
    """

    grid: GridMap
    agents: tuple[Agent, ...]
    moves: int = 8
    cost: str = "distance"
    horizon: int | None = None
    separation: float = 0.0
    separation_check: str = "motion"
    communication: tuple[CommunicationWindow, ...] = ()
    name: str = ""
    source: str | None = None
    control: Mapping[str, Any] | None = field(default=None, compare=False)
    files: tuple[str, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))
        object.__setattr__(self, "communication", tuple(self.communication))
        if self.control is not None and not isinstance(self.control, MappingProxyType):
            object.__setattr__(self, "control", MappingProxyType(dict(self.control)))
        self._check_options()
        self._check_agents()
        self._check_communication()

    def __getstate__(self) -> dict[str, Any]:
        # a read-only mappingproxy cannot be pickled: ship the control section as a dict
        # (Dask tasks and the protocol's agent processes send scenarios as values)
        state = dict(self.__dict__)
        if state.get("control") is not None:
            state["control"] = dict(state["control"])
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        if state.get("control") is not None:
            state = {**state, "control": MappingProxyType(dict(state["control"]))}
        self.__dict__.update(state)

    # -- validation -------------------------------------------------------
    def _check_options(self) -> None:
        if self.moves not in MOVES or isinstance(self.moves, bool):
            raise ScenarioError("expected 4 or 8", key="moves", value=self.moves)
        if self.cost not in COST_RULES:
            raise ScenarioError("expected distance or time", key="cost", value=self.cost)
        if self.separation_check not in SEPARATION_CHECKS:
            raise ScenarioError(
                "expected motion or steps",
                key="constraints.separation_check",
                value=self.separation_check,
            )
        if self.horizon is not None:
            object.__setattr__(self, "horizon", check_horizon(self.horizon))
        _check_distance(self.separation, "constraints.separation", allow_zero=True)
        object.__setattr__(self, "separation", float(self.separation))

    def _check_agents(self) -> None:
        if not self.agents:
            raise ScenarioError("expected at least one agent", key="agents", value=[])
        names: dict[str, int] = {}
        starts: dict[Cell, int] = {}
        goals: dict[Cell, int] = {}
        for k, a in enumerate(self.agents):
            if not isinstance(a.name, str) or not a.name:
                raise ScenarioError(
                    "expected a non-empty name", key=f"agents[{k}].name", value=a.name
                )
            if a.name in names:
                raise ScenarioError("duplicate agent name", key=f"agents[{k}].name", value=a.name)
            names[a.name] = k
            for what, cell, seen in (("start", a.start, starts), ("goal", a.goal, goals)):
                key = f"agents[{k}].{what}"
                if not self.grid.contains(cell):
                    raise ScenarioError(
                        f"off the {self.grid.width}x{self.grid.height} map",
                        key=key,
                        value=list(cell),
                    )
                if not self.grid.is_free(cell):
                    raise ScenarioError("on a blocked cell", key=key, value=list(cell))
                if cell in seen:
                    other = self.agents[seen[cell]].name
                    raise ScenarioError(
                        f"agents {other!r} and {a.name!r} share a {what}", key=key, value=list(cell)
                    )
                seen[cell] = k

    def _check_communication(self) -> None:
        k_max = len(self.agents)
        key = "constraints.communication"
        scheduled = len(self.communication) > 1 or (
            len(self.communication) == 1 and self.communication[0].last is not None
        )
        expected_first = 0
        for i, w in enumerate(self.communication):
            wkey = f"{key}.schedule[{i}]" if scheduled else key
            _check_distance(w.distance, f"{wkey}.distance", allow_zero=False)
            for pair in w.pairs:
                k, l = pair
                if not (0 <= k < k_max and 0 <= l < k_max) or k == l:
                    raise ScenarioError(
                        "expected two different agents", key=f"{wkey}.pairs", value=list(pair)
                    )
                if self.separation > 0 and w.distance < self.separation:
                    raise ScenarioError(
                        f"communication distance below the separation distance {self.separation:g}"
                        f" for pair {self.agents[k].name}-{self.agents[l].name}",
                        key=f"{wkey}.distance",
                        value=w.distance,
                    )
            if not scheduled:
                continue
            if w.first != expected_first:
                what = "must start at step 0" if i == 0 else f"must start at step {expected_first}"
                raise ScenarioError(
                    f"window {what} (windows may not overlap or leave gaps)",
                    key=f"{wkey}.from",
                    value=w.first,
                )
            if w.last is None or w.last < w.first:
                raise ScenarioError(
                    "window must end at or after its start", key=f"{wkey}.to", value=w.last
                )
            if self.horizon is not None and w.last > self.horizon:
                raise ScenarioError(
                    f"window ends after the horizon {self.horizon}", key=f"{wkey}.to", value=w.last
                )
            expected_first = w.last + 1
        if scheduled and self.horizon is not None and expected_first != self.horizon + 1:
            raise ScenarioError(
                f"schedule leaves steps {expected_first}..{self.horizon} uncovered",
                key=f"{key}.schedule",
                value=expected_first - 1,
            )

    def __repr__(self) -> str:
        g = self.grid
        name = f"{self.name!r}, " if self.name else ""
        return (
            f"Scenario({name}{g.width}x{g.height} map, {self.num_agents} agents, moves={self.moves}, "
            f"cost={self.cost!r}, horizon={self.horizon}, separation={self.separation:g} "
            f"({self.separation_check}), communication windows={len(self.communication)})"
        )

    # -- derived views ------------------------------------------------------
    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def agent_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.agents)

    def index_of(self, name: str) -> int:
        """The index of the agent called ``name``.

        Parameters
        ----------
        name : str
            An agent's name.

        Returns
        -------
        int
            Its position in :attr:`agents`.

        Raises
        ------
        KeyError
            If no agent has that name.

        Examples
        --------
        >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (0, 0)),
        ...     Agent("b", (1, 0), (1, 0))))
        >>> s.index_of("b")
        1
        """
        for k, a in enumerate(self.agents):
            if a.name == name:
                return k
        raise KeyError(name)

    @property
    def starts(self) -> np.ndarray:
        """``(K, 2)`` start cells."""
        return np.array([a.start for a in self.agents], dtype=int)

    @property
    def goals(self) -> np.ndarray:
        """``(K, 2)`` goal cells."""
        return np.array([a.goal for a in self.agents], dtype=int)

    @property
    def has_communication(self) -> bool:
        return any(w.pairs for w in self.communication)

    @property
    def is_scheduled(self) -> bool:
        """True for a switching topology (a ``schedule`` of windows)."""
        return any(w.last is not None for w in self.communication)

    def communication_limits(self, horizon: int) -> np.ndarray:
        """``(horizon + 1, K, K)`` array of pi_kl(t), ``inf`` where unconstrained.

        The last window of a schedule stays active when ``horizon`` runs past it
        (only possible when the scenario leaves the horizon to the planner).

        Parameters
        ----------
        horizon : int
            ``tau``: the limits cover steps ``0..horizon``.

        Returns
        -------
        (horizon + 1, K, K) float array, read-only
            ``limits[t, k, l]`` is the distance ``pi`` that agents ``k`` and ``l``
            must keep within at step ``t`` (symmetric in ``k, l``), ``inf`` where
            no window constrains the pair.

        Examples
        --------
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)),
        ...     Agent("b", (2, 0), (2, 0))), communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),))
        >>> s.communication_limits(1)[:, 0, 1].tolist()
        [2.0, 2.0]
        """
        k = self.num_agents
        limits = np.full((horizon + 1, k, k), np.inf)
        pairs, rows = self.communication_rows(horizon)
        limits[:, pairs[:, 0], pairs[:, 1]] = rows.T
        limits[:, pairs[:, 1], pairs[:, 0]] = rows.T
        limits.setflags(write=False)
        return limits

    def communication_rows(self, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """The pairs some window constrains and their ``pi_kl(t)``: :meth:`communication_limits`, sparse.

        A team of hundreds of agents with a few communication links needs
        memory for the links only, not for every pair and step.

        Parameters
        ----------
        horizon : int
            ``tau``: the rows cover steps ``0..horizon``.

        Returns
        -------
        pairs : (P, 2) int array
            Each pair once, ``k < l``, in increasing order.
        rows : (P, horizon + 1) float array
            ``rows[p, t] = communication_limits(horizon)[t, k, l]`` (``inf``
            at steps no window constrains the pair).

        Examples
        --------
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)),
        ...     Agent("b", (2, 0), (2, 0))), communication=(CommunicationWindow(0, None, ((1, 0),), 2.0),))
        >>> pairs, rows = s.communication_rows(1)
        >>> pairs.tolist(), rows.tolist()
        ([[0, 1]], [[2.0, 2.0]])
        """
        found: dict[tuple[int, int], np.ndarray] = {}
        for i, w in enumerate(self.communication):
            last_window = i == len(self.communication) - 1
            stop = horizon if (w.last is None or last_window) else min(w.last, horizon)
            if w.first > horizon:
                continue
            for a, b in w.pairs:
                row = found.setdefault((min(a, b), max(a, b)), np.full(horizon + 1, np.inf))
                row[w.first : stop + 1] = w.distance
        keys = sorted(found)
        pairs = np.array(keys, dtype=np.int64).reshape(-1, 2)
        rows = np.array([found[key] for key in keys], dtype=float).reshape(-1, horizon + 1)
        return pairs, rows

    def communication_pairs(self, horizon: int) -> list[tuple[int, int, int, float]]:
        """Every active ``(t, k, l, pi)`` with ``k < l``, in step order.

        Parameters
        ----------
        horizon : int
            ``tau``: steps ``0..horizon`` are listed.

        Returns
        -------
        list of (int, int, int, float)
            Step ``t``, agents ``k < l`` and their distance limit ``pi``, the
            finite entries of :meth:`communication_limits`.

        Examples
        --------
        >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)),
        ...     Agent("b", (2, 0), (2, 0))), communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),))
        >>> s.communication_pairs(1)
        [(0, 0, 1, 2.0), (1, 0, 1, 2.0)]
        """
        limits = self.communication_limits(horizon)
        t, k, l = np.nonzero(np.isfinite(limits))
        keep = k < l
        return [
            (int(a), int(b), int(c), float(limits[a, b, c]))
            for a, b, c in zip(t[keep], k[keep], l[keep])
        ]

    def with_horizon(self, horizon: int | None) -> Scenario:
        """The same scenario with another horizon (validated again).

        Parameters
        ----------
        horizon : int or None
            The new ``tau``; ``None`` leaves it to the planner.

        Returns
        -------
        Scenario
            A new value; ``self`` is unchanged.

        Raises
        ------
        ScenarioError
            If the horizon is invalid, or a communication schedule no longer
            covers steps ``0..horizon`` exactly.

        Examples
        --------
        >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),))
        >>> s.with_horizon(5).horizon, s.horizon
        (5, None)
        """
        return replace(self, horizon=horizon)


def check_horizon(value: Any) -> int:
    """A horizon as an ``int`` in ``0..MAX_HORIZON`` (a scenario's, or a method's option).

    Parameters
    ----------
    value : Any
        The horizon given.

    Returns
    -------
    int
        The same number.

    Raises
    ------
    ScenarioError
        Not an integer (a bool is not), below 0 or above :data:`MAX_HORIZON`; the key is ``horizon``.

    Examples
    --------
    >>> check_horizon(6)
    6
    >>> check_horizon(-1)
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: horizon: must be >= 0 (got -1)
    """
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
        raise ScenarioError("expected an integer", key="horizon", value=value)
    if value < 0:
        raise ScenarioError("must be >= 0", key="horizon", value=value)
    if value > MAX_HORIZON:
        raise ScenarioError(f"must be <= {MAX_HORIZON}", key="horizon", value=value)
    return int(value)


def _check_distance(value: Any, key: str, *, allow_zero: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ScenarioError("expected a number", key=key, value=value)
    if math.isnan(value) or math.isinf(value):
        raise ScenarioError("expected a finite number", key=key, value=value)
    if value < 0 or (value == 0 and not allow_zero):
        raise ScenarioError(
            "must be > 0" if not allow_zero else "must be >= 0", key=key, value=value
        )
