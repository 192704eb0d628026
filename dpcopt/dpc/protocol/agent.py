"""One DPC agent as an actor: its own path, its own weights, and what it has heard.

An :class:`Agent` never reads another agent's state: it sees only the
:class:`~dpcopt.dpc.protocol.messages.State` messages (bytes) its backend
hands it each round, and returns the hop transmissions it wants sent. The same
class runs in-process (:mod:`~dpcopt.dpc.protocol.simulated`) and one per OS
process (:mod:`~dpcopt.dpc.protocol.processes`).

Each round, :meth:`Agent.step`

1. reads its inbox: a broadcast not seen before (a new ``(origin, seq)``) is
   relayed to the agent's children in the origin's tree, and a newer path
   version replaces the one in its *view* (the latest path heard from each
   agent, with its version number);
2. acts, on its view only (stale or not):

   - *repair*: if its own path violates a constraint against a path it has
     heard, with probability ``1 - inertia`` (a seeded coin, which breaks the
     symmetry of simultaneous replanning) it grows its own weights ``W[k, :, t]``
     where its view violates (:func:`dpcopt.dpc.weights.increment_weights`,
     eq. 23) and replans by the same exact best response as centralised DPC
     (:func:`dpcopt.dpc.penalties.penalty_arrays` and
     :func:`dpcopt.paths.cheapest_path`, eq. 24), paths it has not heard
     unpriced;
   - *improve*: if it has heard everyone, its view is violation-free and its
     path costs more than its own bound, with the same coin it takes its best
     response with hard constraints (as centralised improvement sweeps) when
     that is valid against its view and cheaper, at most ``max_improve_sweeps``
     times in a run;

3. decides whether it is *content*: it has heard a path from everyone, the
   whole view is violation-free, and it would not change (its cost meets its
   bound, or no cheaper valid path exists against this view, or its
   improvement budget is spent). Content with view vector ``V`` (the versions
   of the paths it holds), it *announces* ``V``;
4. *decides* when it knows that every agent announced its own ``V``: each
   announcement carries the set of agents its sender knows to have announced
   the same vector (its *support*), and the agent unites the supports it hears
   for each vector, so that this knowledge also travels second-hand;
5. broadcasts its state when its path, its announcement or its decision
   changed, and again when ``resend`` rounds have passed without it sending
   or hearing a new path version, which repairs losses.

Why deciding is safe: a content agent does not change while its view does
not, and its view changes only when another agent changes its path. If every
agent announced ``V``, the first change after those announcements would have
to be caused by an earlier change by an agent that had already announced
``V``: there is none, so the paths of ``V`` are final, and they are the plan.
Support bits are only ever set by the agent they name, so an agent that
knows all ``K`` bits for ``V`` knows that every agent announced ``V``.
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.improve import HARD_WEIGHT
from dpcopt.dpc.loop import COST_TOLERANCE, path_costs
from dpcopt.dpc.options import Settings
from dpcopt.dpc.penalties import pair_violations, path_moves, penalty_arrays, penalty_model
from dpcopt.dpc.protocol.messages import State
from dpcopt.dpc.protocol.network import Topology
from dpcopt.dpc.weights import increment_weights
from dpcopt.graph import grid_graph, time_expanded_graph
from dpcopt.paths import cheapest_path
from dpcopt.scenario import Scenario

__all__ = ["Agent", "Report"]

Report = tuple
"""What an agent tells the observer each round (not a protocol message):
``(version, cells, announce, decided, max_weight, acted)``."""


class Agent:
    """Agent ``k`` of ``scenario`` at ``horizon`` (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The mission, known to every agent: map, constraints, starts and goals.
    k : int
    horizon : int
    settings : Settings
        The DPC options (``step``, ``increment``, ``scope``, ``avoid``,
        ``jitter``, ``inertia``, ``improve``, ``max_improve_sweeps``, ``seed``).
    topology : Topology
        The communication graph, for relaying.
    resend : int
        Quiet rounds before the agent broadcasts its state again.

    Raises
    ------
    ValueError
        From :meth:`start`, when the agent has no path at ``horizon``.

    Examples
    --------
    Two agents on rows 0 and 2 of an empty 3 x 3 grid (no conflict), horizon 4:

    >>> import inspect
    >>> from dpcopt.dpc import solve_dpc
    >>> from dpcopt.dpc.options import Settings
    >>> from dpcopt.dpc.protocol.network import topology
    >>> from dpcopt.scenario import Agent as Vehicle, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
    ...     separation_check="steps",
    ...     agents=(Vehicle("a", (0, 0), (2, 0)), Vehicle("b", (0, 2), (2, 2))))
    >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
    >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})

    >>> topo = topology(s)
    >>> a, b = (Agent(s, k, 4, settings, topo, resend=4) for k in range(2))
    >>> to_b, to_a = a.start(), b.start()
    >>> _ = a.step(1, [raw for _, raw in to_a]); _ = b.step(1, [raw for _, raw in to_b])
    >>> a.vector(), a.announce, a.decided  # content with (1, 1), not yet sure b is
    ((1, 1), (1, 1), False)
    """

    def __init__(
        self,
        scenario: Scenario,
        k: int,
        horizon: int,
        settings: Settings,
        topology: Topology,
        *,
        resend: int,
    ) -> None:
        self.k, self.settings, self.topology, self.resend = k, settings, topology, int(resend)
        self.rule = scenario.cost
        # Built by the agent itself from the mission: nothing is shared with the others.
        self.model = penalty_model(scenario, horizon)
        graph = grid_graph(scenario.grid, scenario.moves)
        agent = scenario.agents[k]
        self.teg = time_expanded_graph(graph, agent.start, agent.goal, horizon)
        self.goal = np.array([graph.node(agent.goal)])
        k_all = scenario.num_agents
        starts = np.asarray(scenario.starts, dtype=np.int64)
        # Paths not heard yet hold the start cell; they are masked out everywhere.
        self.cells = np.repeat(starts[:, None, :], horizon + 1, axis=1)
        self.known = np.zeros(k_all, dtype=bool)
        self.versions = np.zeros(k_all, dtype=np.int64)
        self.seen = np.zeros(k_all, dtype=np.int64)
        self.full = (1 << k_all) - 1
        self.support: dict[tuple[int, ...], int] = {}  # vector -> who announced it (bits)
        self.weights = np.zeros((k_all, horizon + 1))
        self.rng = np.random.default_rng([int(settings.seed), 2, k])
        self.budget = settings.max_improve_sweeps if settings.improve else 0
        self.seq = 0
        self.announce: tuple[int, ...] | None = None
        self.decided = False
        self.last_sent = self.last_news = 0
        self.acted = False
        self._checked: tuple[int, ...] | None = None  # view for which no improvement exists
        self._valid_for: tuple[tuple[int, ...], bool] | None = None
        self._row_for: tuple[tuple[int, ...], np.ndarray] | None = None
        self._reported = 0
        self.lower = float("inf")
        self.cost = float("inf")

    # -- the protocol ------------------------------------------------------
    def start(self, now: int = 0) -> list[tuple[int, bytes]]:
        """Plan alone (the cheapest path, which is also the agent's bound) and broadcast it.

        Parameters
        ----------
        now : int
            The round (default 0).

        Returns
        -------
        list of (int, bytes)
            The hop transmissions: the first hop of the agent's state
            broadcast, ``(neighbour, payload)``.

        Raises
        ------
        ValueError
            When the agent has no path at this horizon.

        Examples
        --------
        >>> import inspect
        >>> from dpcopt.dpc import solve_dpc
        >>> from dpcopt.dpc.options import Settings
        >>> from dpcopt.dpc.protocol.network import topology
        >>> from dpcopt.scenario import Agent as Vehicle, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
        ...     separation_check="steps",
        ...     agents=(Vehicle("a", (0, 0), (2, 0)), Vehicle("b", (0, 2), (2, 2))))
        >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
        >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})

        >>> topo = topology(s)
        >>> a, b = (Agent(s, k, 4, settings, topo, resend=4) for k in range(2))
        >>> [(dst, len(raw)) for dst, raw in a.start()]  # to b: header and 5 cells
        [(1, 35)]
        """
        found = cheapest_path(self.teg, self.rule)
        if not found.found:
            raise ValueError(f"agent {self.k} has no path at this horizon")
        self.lower = float(path_costs(self.model, found.nodes[None], self.goal, self.rule)[0])
        self._set_path(found.nodes)
        self.known[self.k] = True
        return self._originate(now)

    def step(self, now: int, inbox: list[bytes]) -> list[tuple[int, bytes]]:
        """One round: read ``inbox``, act, announce; returns ``(neighbour, payload)`` to send.

        See the module docstring for what the agent does.

        Parameters
        ----------
        now : int
            The round, ``>= 1``.
        inbox : list of bytes
            The payloads the network delivers to this agent in round ``now``.

        Returns
        -------
        list of (int, bytes)
            Relays of the new broadcasts heard, then the agent's own state
            broadcast when it changed or ``resend`` quiet rounds passed.

        Examples
        --------
        >>> import inspect
        >>> from dpcopt.dpc import solve_dpc
        >>> from dpcopt.dpc.options import Settings
        >>> from dpcopt.dpc.protocol.network import topology
        >>> from dpcopt.scenario import Agent as Vehicle, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
        ...     separation_check="steps",
        ...     agents=(Vehicle("a", (0, 0), (2, 0)), Vehicle("b", (0, 2), (2, 2))))
        >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
        >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})

        >>> topo = topology(s)
        >>> a, b = (Agent(s, k, 4, settings, topo, resend=4) for k in range(2))
        >>> to_b, to_a = a.start(), b.start()
        >>> [(dst, len(raw)) for dst, raw in a.step(1, [raw for _, raw in to_a])]
        [(1, 44)]
        """
        out: list[tuple[int, bytes]] = []
        news = False
        for raw in inbox:
            o, seq, version = State.peek(raw)
            if o == self.k or seq <= self.seen[o]:
                continue
            self.seen[o] = seq
            out.extend((c, raw) for c in self.topology.children[o][self.k])
            cells, announce, support = State.body(raw)
            if version > self.versions[o]:
                self.versions[o] = version
                self.cells[o] = cells
                self.known[o] = True
                news = True
            if announce is not None:
                self.support[announce] = self.support.get(announce, 0) | support
        if news:
            self.last_news = now
            self._forget_old()
        self.acted = self._act()
        announce = self.vector() if self._content() else None
        if announce is not None:
            self.support[announce] = self.support.get(announce, 0) | (1 << self.k)
        decided = announce is not None and self.support[announce] == self.full
        changed = self.acted or announce != self.announce or decided != self.decided
        self.announce, self.decided = announce, decided
        if changed or now - max(self.last_sent, self.last_news) >= self.resend:
            out.extend(self._originate(now))
        return out

    def report(self) -> Report:
        """The observer's telemetry: ``(version, cells, announce, decided, max_weight, acted)``.

        ``cells`` is None when the path has not changed since the last report.

        Returns
        -------
        tuple
            ``version`` (int) of the agent's path, ``cells`` (list of
            ``[x, y]`` or None), ``announce`` (tuple or None), ``decided``
            (bool), ``max_weight`` (float, its largest weight) and ``acted``
            (bool, it replanned this round).

        Examples
        --------
        >>> import inspect
        >>> from dpcopt.dpc import solve_dpc
        >>> from dpcopt.dpc.options import Settings
        >>> from dpcopt.dpc.protocol.network import topology
        >>> from dpcopt.scenario import Agent as Vehicle, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
        ...     separation_check="steps",
        ...     agents=(Vehicle("a", (0, 0), (2, 0)), Vehicle("b", (0, 2), (2, 2))))
        >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
        >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})

        >>> topo = topology(s)
        >>> a, b = (Agent(s, k, 4, settings, topo, resend=4) for k in range(2))
        >>> _ = a.start(); a.report()
        (1, [[0, 0], [1, 0], [2, 0], [2, 0], [2, 0]], None, False, 0.0, False)
        >>> a.report()[1] is None
        True
        """
        version = int(self.versions[self.k])
        changed, self._reported = version != self._reported, version
        return (
            version,
            self.cells[self.k].tolist() if changed else None,
            self.announce,
            self.decided,
            float(self.weights.max()) if self.weights.size else 0.0,
            self.acted,
        )

    def vector(self) -> tuple[int, ...] | None:
        """The versions of the paths in the view, or None while someone is unheard.

        Returns
        -------
        tuple of int or None
            One version per agent, in agent order.

        Examples
        --------
        >>> import inspect
        >>> from dpcopt.dpc import solve_dpc
        >>> from dpcopt.dpc.options import Settings
        >>> from dpcopt.dpc.protocol.network import topology
        >>> from dpcopt.scenario import Agent as Vehicle, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(3, 3), moves=4, cost="time", separation=1.0,
        ...     separation_check="steps",
        ...     agents=(Vehicle("a", (0, 0), (2, 0)), Vehicle("b", (0, 2), (2, 2))))
        >>> defaults = {k: p.default for k, p in inspect.signature(solve_dpc).parameters.items()}
        >>> settings = Settings(**{k: defaults[k] for k in Settings.__dataclass_fields__})

        >>> topo = topology(s)
        >>> a, b = (Agent(s, k, 4, settings, topo, resend=4) for k in range(2))
        >>> _ = a.start(); a.vector() is None
        True
        """
        return tuple(self.versions.tolist()) if self.known.all() else None

    # -- internals -----------------------------------------------------------
    def _originate(self, now: int) -> list[tuple[int, bytes]]:
        self.seq += 1
        self.seen[self.k] = self.seq
        self.last_sent = now
        raw = State(
            self.k,
            self.seq,
            int(self.versions[self.k]),
            tuple(map(tuple, self.cells[self.k].tolist())),
            self.announce,
            self.support.get(self.announce, 0) if self.announce is not None else 0,
        ).encode()
        return [(c, raw) for c in self.topology.children[self.k][self.k]]

    def _forget_old(self) -> None:
        """Drop the supports of vectors older than the view: they can never be decided."""
        for vector in [v for v in self.support if any(a < b for a, b in zip(v, self.versions))]:
            del self.support[vector]

    def _set_path(self, nodes: np.ndarray) -> bool:
        cells = self.model.graph.cells[nodes]
        if self.versions[self.k] > 0 and np.array_equal(cells, self.cells[self.k]):
            return False
        self.cells[self.k] = cells
        self.versions[self.k] += 1
        self.cost = float(path_costs(self.model, nodes[None], self.goal, self.rule)[0])
        return True

    def _row(self, cells: np.ndarray) -> np.ndarray:
        """``V[k, l, t]`` against the heard paths (unheard ones zero)."""
        v = pair_violations(self.model, cells, rows=np.array([self.k]))[0]
        v[~self.known] = 0.0
        return v

    def _respond(self, weights: np.ndarray, *, jitter: bool) -> np.ndarray:
        w = np.where(self.known[:, None], weights, 0.0)
        node, edge = penalty_arrays(
            self.model, self.cells, path_moves(self.model, self.cells), self.k, w
        )
        if jitter and self.settings.jitter > 0:
            node += (self.settings.jitter / node.shape[0]) * self.rng.random(node.shape)
        return cheapest_path(self.teg, self.rule, node_penalty=node, edge_penalty=edge).nodes

    def _coin(self) -> bool:
        """True when the agent acts this round (probability ``1 - inertia``)."""
        return self.settings.inertia <= 0 or self.rng.random() >= self.settings.inertia

    def _act(self) -> bool:
        s = self.settings
        key = tuple(self.versions.tolist())
        if self._row_for is None or self._row_for[0] != key:
            self._row_for = (key, self._row(self.cells))
        row = self._row_for[1]
        if row.any():
            if not self._coin():
                return False
            self.weights = increment_weights(
                self.weights[None], row[None], rule=s.increment, step=s.step, scope=s.scope
            )[0]
            priced = self.weights + s.avoid if s.avoid > 0 else self.weights
            return self._set_path(self._respond(priced, jitter=True))
        vector = self.vector()
        if (
            vector is None
            or self.budget <= 0
            or self.cost <= self.lower + COST_TOLERANCE
            or self._checked == vector
            or not self._valid(vector)
            or not self._coin()
        ):
            return False
        nodes = self._respond(np.full_like(self.weights, HARD_WEIGHT), jitter=False)
        trial = self.cells.copy()
        trial[self.k] = self.model.graph.cells[nodes]
        cost = float(path_costs(self.model, nodes[None], self.goal, self.rule)[0])
        if len(nodes) and cost < self.cost - COST_TOLERANCE and not self._row(trial).any():
            self.budget -= 1
            return self._set_path(nodes)
        self._checked = vector
        return False

    def _valid(self, vector: tuple[int, ...]) -> bool:
        """Whether the whole view (every pair, not only this agent's) is violation-free."""
        if self._valid_for is None or self._valid_for[0] != vector:
            self._valid_for = (vector, not pair_violations(self.model, self.cells).any())
        return self._valid_for[1]

    def _content(self) -> bool:
        vector = self.vector()
        if vector is None or not self._valid(vector):
            return False
        return (
            self.cost <= self.lower + COST_TOLERANCE or self.budget <= 0 or self._checked == vector
        )
