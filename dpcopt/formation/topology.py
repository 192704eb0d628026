"""Communication topologies: who uses whose information, fixed or switching.

A :class:`Topology` is a weighted digraph over named agents given by its
adjacency matrix ``A``: ``A[k, l] = a_kl > 0`` means that agent ``k`` uses
agent ``l``'s information (the convention of the paper's eqs. (13) and (19)),
so information flows from ``l`` to ``k``. Its Laplacian is
``L = diag(A 1) - A``. A :class:`SwitchingTopology` is a sequence of time
windows, each with its own topology.

Topology files (YAML or JSON) are read by :mod:`dpcopt.formation.topology_files`.

Examples
--------
>>> t = Topology(("a", "b", "c"), [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
>>> t.laplacian().tolist()
[[0.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]]
>>> t.has_spanning_tree(), sorted(t.to_networkx().edges())
(True, [('a', 'b'), ('b', 'c')])
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np

from dpcopt.errors import InputError

__all__ = [
    "Topology",
    "SwitchingTopology",
    "topology_from_scenario",
    "switching_topology_from_scenario",
]


def _check_agents(agents: Any, *, file: str | None = None, key: str = "agents") -> tuple[str, ...]:
    if isinstance(agents, (str, bytes)) or not isinstance(agents, Iterable):
        raise InputError("expected a list of agent names", file=file, key=key, value=agents)
    names = tuple(agents)
    if not names:
        raise InputError("expected at least one agent", file=file, key=key, value=[])
    seen: set[str] = set()
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise InputError(
                "expected a non-empty string (quote names that look like numbers)",
                file=file,
                key=f"{key}[{i}]",
                value=name,
            )
        if name in seen:
            raise InputError("duplicate agent name", file=file, key=f"{key}[{i}]", value=name)
        seen.add(name)
    return names


@dataclass(frozen=True, eq=False)
class Topology:
    """A weighted communication digraph over named agents.

    Parameters
    ----------
    agents : tuple of str
        Unique, non-empty names; ``K = len(agents)``.
    adjacency : array_like, shape (K, K)
        ``a_kl >= 0``, finite, zero diagonal; ``a_kl > 0``: agent ``k`` uses
        agent ``l``'s information. Stored as a read-only float array.

    Examples
    --------
    >>> Topology.undirected(("a", "b", "c"), [("a", "b"), ("b", "c")]).adjacency.tolist()
    [[0.0, 1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
    >>> Topology(("a", "b"), [[0, 1], [0, 0]]).has_spanning_tree()
    True
    >>> Topology(("a", "b"), [[0, 0], [0, 0]]).has_spanning_tree()
    False
    """

    agents: tuple[str, ...]
    adjacency: np.ndarray

    def __post_init__(self) -> None:
        agents = _check_agents(self.agents)
        object.__setattr__(self, "agents", agents)
        k = len(agents)
        try:
            a = np.array(self.adjacency, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"expected {k}x{k} numbers ({exc})",
                key="adjacency",
                value=self.adjacency,
            ) from None
        if a.shape != (k, k):
            raise InputError(
                f"expected shape ({k}, {k}) for {k} agents", key="adjacency", value=list(a.shape)
            )
        if not np.all(np.isfinite(a)):
            raise InputError("expected finite weights", key="adjacency", value="nan or inf")
        if np.any(a < 0):
            raise InputError("expected weights >= 0", key="adjacency", value=float(a.min()))
        if np.any(np.diag(a) != 0):
            i = int(np.flatnonzero(np.diag(a))[0])
            raise InputError(
                "expected a zero diagonal (no self-loops)", key="adjacency", value=agents[i]
            )
        a.setflags(write=False)
        object.__setattr__(self, "adjacency", a)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Topology):
            return NotImplemented
        return self.agents == other.agents and np.array_equal(self.adjacency, other.adjacency)

    def __hash__(self) -> int:
        return hash((self.agents, self.adjacency.tobytes()))

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    def index_of(self, name: str) -> int:
        """The index ``k`` of agent ``name`` (its row and column of ``adjacency``).

        Parameters
        ----------
        name : str
            An agent's name.

        Returns
        -------
        int
            Its position in ``agents``.

        Raises
        ------
        ValueError
            When there is no such agent.

        Examples
        --------
        >>> Topology.complete(("a", "b")).index_of("b")
        1
        """
        return self.agents.index(name)

    def laplacian(self) -> np.ndarray:
        """``L = diag(A 1) - A`` (row sums zero), a new writable array.

        Returns
        -------
        numpy.ndarray
            ``L``, float, shape ``(K, K)``.

        Examples
        --------
        >>> Topology(("a", "b"), [[0, 2], [0, 0]]).laplacian().tolist()
        [[2.0, -2.0], [0.0, 0.0]]
        """
        a = self.adjacency
        return np.diag(a.sum(axis=1)) - a

    def to_networkx(self) -> nx.DiGraph:
        """The information-flow digraph: an edge ``l -> k`` with ``weight=a_kl``.

        Edges point the way information travels (from the agent measured to the
        agent that uses it), so a directed spanning tree of the topology is a
        spanning arborescence of this graph, rooted at an agent whose
        information reaches everyone.

        Returns
        -------
        networkx.DiGraph
            Nodes: the agent names; edges ``l -> k`` for ``a_kl > 0``.

        Examples
        --------
        >>> list(Topology(("a", "b"), [[0, 0], [3, 0]]).to_networkx().edges(data="weight"))
        [('a', 'b', 3.0)]
        """
        g = nx.DiGraph()
        g.add_nodes_from(self.agents)
        ks, ls = np.nonzero(self.adjacency)
        g.add_weighted_edges_from(
            (self.agents[l], self.agents[k], float(self.adjacency[k, l]))
            for k, l in zip(ks, ls, strict=True)
        )
        return g

    def spanning_tree_roots(self) -> tuple[str, ...]:
        """Agents that can root a directed spanning tree (empty: there is none).

        The roots are the members of the unique source strongly connected
        component of the information-flow graph, when there is exactly one.

        Returns
        -------
        tuple of str
            Those agents, in the order of ``agents``.

        Examples
        --------
        >>> Topology(("a", "b", "c"), [[0, 1, 0], [1, 0, 0], [0, 1, 0]]).spanning_tree_roots()
        ('a', 'b')
        """
        g = self.to_networkx()
        cond = nx.condensation(g)
        sources = [c for c in cond.nodes if cond.in_degree(c) == 0]
        if len(sources) != 1:
            return ()
        members = cond.nodes[sources[0]]["members"]
        return tuple(a for a in self.agents if a in members)

    def has_spanning_tree(self) -> bool:
        """True when some agent's information reaches every agent (a directed spanning tree).

        Returns
        -------
        bool
            ``bool(spanning_tree_roots())``.

        Examples
        --------
        >>> Topology(("a", "b", "c"), [[0, 0, 0], [1, 0, 0], [1, 0, 0]]).has_spanning_tree()
        True
        """
        return bool(self.spanning_tree_roots())

    def is_symmetric(self) -> bool:
        """True when ``a_kl = a_lk`` for every pair (an undirected graph).

        Returns
        -------
        bool
            Whether ``adjacency`` equals its transpose exactly.

        Examples
        --------
        >>> Topology.complete(("a", "b")).is_symmetric(), Topology(("a", "b"), [[0, 1], [0, 0]]).is_symmetric()
        (True, False)
        """
        return bool(np.array_equal(self.adjacency, self.adjacency.T))

    @classmethod
    def undirected(
        cls,
        agents: Sequence[str],
        pairs: Iterable[Sequence[Any]],
        *,
        weight: float = 1.0,
    ) -> Topology:
        """Symmetric topology from pairs ``(k, l)`` or ``(k, l, w)``, by name or index.

        Examples
        --------
        >>> Topology.undirected(("a", "b"), [(0, 1, 2.0)]).adjacency.tolist()
        [[0.0, 2.0], [2.0, 0.0]]
        """
        agents = _check_agents(agents)
        a = np.zeros((len(agents), len(agents)))
        for pair in pairs:
            if len(pair) not in (2, 3):
                raise InputError("expected (k, l) or (k, l, w)", key="pairs", value=pair)
            k, l = (_agent_index(agents, p, key="pairs") for p in pair[:2])
            w = float(pair[2]) if len(pair) == 3 else float(weight)
            a[k, l] = a[l, k] = w
        return cls(agents, a)

    @classmethod
    def complete(cls, agents: Sequence[str], *, weight: float = 1.0) -> Topology:
        """Every agent uses every other agent's information with weight ``weight``.

        Examples
        --------
        >>> Topology.complete(("a", "b", "c")).laplacian().diagonal().tolist()
        [2.0, 2.0, 2.0]
        """
        agents = _check_agents(agents)
        k = len(agents)
        return cls(agents, float(weight) * (np.ones((k, k)) - np.eye(k)))


def _agent_index(agents: tuple[str, ...], who: Any, *, key: str, file: str | None = None) -> int:
    if isinstance(who, (int, np.integer)) and not isinstance(who, bool):
        if 0 <= who < len(agents):
            return int(who)
    elif isinstance(who, str) and who in agents:
        return agents.index(who)
    raise InputError(
        f"unknown agent (expected one of {list(agents)})", file=file, key=key, value=who
    )


@dataclass(frozen=True)
class SwitchingTopology:
    """Topologies over time windows ``[from, to]`` (inclusive, the caller's time unit).

    Windows are sorted and do not overlap (``to_i < from_{i+1}``). A window
    holds until the next one starts (so integer-step windows also cover the
    continuous time between steps) and the last one stays active after its
    ``to`` (as :meth:`dpcopt.scenario.Scenario.communication_limits` does).

    Parameters
    ----------
    agents : tuple of str
        Unique, non-empty names, the same (and in the same order) as every
        window's topology.
    windows : tuple of (from, to, Topology)
        At least one window; ``from`` finite, ``to >= from`` (``inf``
        allowed), each ``from`` after the previous ``to``. Stored with the
        times as floats.

    Raises
    ------
    InputError
        No windows, a malformed window, bad or overlapping times, or a
        topology over other agents (key ``schedule[i]...``).

    Examples
    --------
    >>> a, b = Topology.complete(("x", "y")), Topology(("x", "y"), [[0, 1], [0, 0]])
    >>> s = SwitchingTopology(("x", "y"), ((0, 4, a), (5, 9, b)))
    >>> s.at(4.5) is a, s.at(7) is b, s.at(12) is b
    (True, True, True)
    >>> s.union().adjacency.tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """

    agents: tuple[str, ...]
    windows: tuple[tuple[float, float, Topology], ...]

    def __post_init__(self) -> None:
        agents = _check_agents(self.agents)
        object.__setattr__(self, "agents", agents)
        windows = tuple(tuple(w) for w in self.windows)
        if not windows:
            raise InputError("expected at least one window", key="schedule", value=[])
        previous_to = -math.inf
        checked = []
        for i, w in enumerate(windows):
            key = f"schedule[{i}]"
            if len(w) != 3 or not isinstance(w[2], Topology):
                raise InputError("expected (from, to, Topology)", key=key, value=w)
            start, stop, topo = _time(w[0], f"{key}.from"), _time(w[1], f"{key}.to", inf=True), w[2]
            if stop < start:
                raise InputError(f"ends before it starts at {start:g}", key=f"{key}.to", value=stop)
            if start <= previous_to:
                raise InputError(
                    f"overlaps the previous window, which ends at {previous_to:g}",
                    key=f"{key}.from",
                    value=start,
                )
            if topo.agents != agents:
                raise InputError("topology has other agents", key=key, value=list(topo.agents))
            previous_to = stop
            checked.append((start, stop, topo))
        object.__setattr__(self, "windows", tuple(checked))

    @property
    def topologies(self) -> tuple[Topology, ...]:
        return tuple(w[2] for w in self.windows)

    def at(self, t: float) -> Topology:
        """The topology in force at time ``t``.

        Parameters
        ----------
        t : float
            A time, in the windows' unit; not before the first window's ``from``.

        Returns
        -------
        Topology
            That of the last window starting at or before ``t`` (the same
            object as in ``windows``).

        Raises
        ------
        ValueError
            When ``t`` is before the first window.

        Examples
        --------
        >>> a = Topology.complete(("x", "y"))
        >>> s = SwitchingTopology(("x", "y"), ((2, 3, a),))
        >>> s.at(10) is a
        True
        >>> s.at(1)
        Traceback (most recent call last):
        ...
        ValueError: time 1 is before the first window, which starts at 2.0
        """
        if t < self.windows[0][0]:
            raise ValueError(
                f"time {t} is before the first window, which starts at {self.windows[0][0]}"
            )
        current = self.windows[0][2]
        for start, _, topo in self.windows:
            if start > t:
                break
            current = topo
        return current

    def union(self) -> Topology:
        """The union graph: an edge wherever some mode has one, with its largest weight.

        Returns
        -------
        Topology
            Over the same agents; ``a_kl`` the largest over the windows.

        Examples
        --------
        >>> a, b = Topology(("x", "y"), [[0, 2], [0, 0]]), Topology(("x", "y"), [[0, 1], [1, 0]])
        >>> SwitchingTopology(("x", "y"), ((0, 1, a), (2, 3, b))).union().adjacency.tolist()
        [[0.0, 2.0], [1.0, 0.0]]
        """
        a = np.max(np.stack([w[2].adjacency for w in self.windows]), axis=0)
        return Topology(self.agents, a)


def _time(value: Any, key: str, *, file: str | None = None, inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError("expected a number", file=file, key=key, value=value)
    if math.isnan(value) or (math.isinf(value) and not (inf and value > 0)):
        raise InputError("expected a finite number", file=file, key=key, value=value)
    return float(value)


# -- scenarios ---------------------------------------------------------------


def topology_from_scenario(scenario: Any, t: int = 0) -> Topology:
    """The communication pairs of ``scenario`` active at step ``t``, undirected, unit weight.

    A scenario without a communication constraint puts no limit on who can
    talk to whom, so it gives the complete graph. With constraints, only the
    constrained pairs are links: they are the ones the plan keeps in range.
    Past the end of a schedule the last window stays active.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its agents and ``communication`` windows).
    t : int, default 0
        The plan step, ``>= 0``.

    Returns
    -------
    Topology
        Over ``scenario.agent_names``, weights 0 or 1.

    Raises
    ------
    InputError
        When ``t`` is not an integer ``>= 0`` (key ``t``).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (0, 0)),
    ...     Agent("b", (1, 0), (1, 0)), Agent("c", (2, 0), (2, 0))),
    ...     communication=(CommunicationWindow(0, None, ((0, 1), (1, 2)), 2.0),))
    >>> topology_from_scenario(s).adjacency.tolist()
    [[0.0, 1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
    """
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)) or t < 0:
        raise InputError("expected a step t >= 0", key="t", value=t)
    names = scenario.agent_names
    if not scenario.has_communication:
        return Topology.complete(names)
    limits = scenario.communication_limits(int(t))[int(t)]
    return Topology(names, np.isfinite(limits).astype(float))


def switching_topology_from_scenario(scenario: Any) -> SwitchingTopology:
    """One window per window of the scenario's communication schedule (steps, inclusive).

    A scenario without a schedule gives one window ``[0, horizon]`` (``inf``
    when the horizon is left to the planner).

    Parameters
    ----------
    scenario : Scenario
        The scenario (its agents, ``horizon`` and ``communication`` windows).

    Returns
    -------
    SwitchingTopology
        Times in plan steps; each window's pairs as an undirected unit-weight
        :class:`Topology`, an open-ended window ending at the horizon (or ``inf``).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (0, 0)),
    ...     Agent("b", (1, 0), (1, 0))))
    >>> w = switching_topology_from_scenario(s).windows
    >>> [(t0, t1, t.adjacency.tolist()) for t0, t1, t in w]
    [(0.0, inf, [[0.0, 1.0], [1.0, 0.0]])]
    """
    names = scenario.agent_names
    end = math.inf if scenario.horizon is None else float(scenario.horizon)
    if not scenario.is_scheduled:
        return SwitchingTopology(names, ((0.0, end, topology_from_scenario(scenario, 0)),))
    windows = []
    for w in scenario.communication:
        stop = end if w.last is None else float(w.last)
        windows.append((float(w.first), stop, Topology.undirected(names, w.pairs)))
    return SwitchingTopology(names, tuple(windows))
