"""The network of distributed DPC: who hears whom, relaying, loss, delay, and the tally.

The communication graph
-----------------------
Agents talk over the graph of their *start positions*: ``k`` and ``l`` are
linked when their starts are within the scenario's communication distance
(the largest ``distance`` of its communication windows), whatever pairs the
windows constrain, since a modem reaches whoever is in range. A scenario
without a communication constraint has no range to speak of and gets the
complete graph (every agent hears every other directly); so does a scenario
whose range graph is disconnected (say so in ``Topology.rule``), since the
agents could otherwise never agree.

Relaying
--------
A message is *originated* by one agent and reaches the others by
source-rooted broadcast trees: every agent knows the graph (it is built from
the start positions, which the mission gives to everyone) and so the
breadth-first tree rooted at each origin (ties broken by the smaller index);
on receiving a message it has not seen (a new ``(origin, seq)``, sequence
numbers growing per origin), an agent relays it to its children in the
origin's tree. A broadcast costs ``K - 1`` hop transmissions on any connected
graph, and one hop on a complete graph. A hop that is lost loses the subtree
behind it for that message; the protocol's periodic re-broadcasts repair it.

Each hop transmission independently is lost with probability ``loss`` and is
otherwise delivered ``1 + delay`` rounds after it was sent (``delay`` drawn
per hop, see :class:`DelayModel`): a message sent in round ``r`` with delay 0
is read in round ``r + 1``, so relaying costs one round per hop.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dpcopt.errors import OptionError
from dpcopt.scenario import Scenario

__all__ = ["DelayModel", "Topology", "Tally", "Network", "topology", "check_loss"]


@dataclass(frozen=True)
class DelayModel:
    """Extra rounds a hop takes, drawn per hop: ``values[i]`` with probability ``weights[i]``.

    Parsed from the ``delay`` option by :meth:`parse`: an integer ``d >= 0``
    (always ``d``), ``"uniform:A-B"`` (an integer uniformly in ``A..B``), or a
    mapping ``{rounds: weight}`` (a discrete distribution, weights normalised).

    Attributes
    ----------
    values : tuple of int
        The possible extra rounds, each ``>= 0`` (increasing when parsed).
    weights : tuple of float
        Their probabilities, ``>= 0``, summing to 1.

    Raises
    ------
    ValueError
        At construction, for lengths that differ, no value, a negative value
        or weight, or weights that do not sum to 1 (:meth:`parse` raises an
        :class:`~dpcopt.errors.OptionError` instead).

    Examples
    --------
    >>> DelayModel.parse(2).values, DelayModel.parse("uniform:0-3").values
    ((2,), (0, 1, 2, 3))
    >>> DelayModel.parse({0: 3, 4: 1}).weights
    (0.75, 0.25)
    >>> DelayModel.parse("soon")
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: delay: expected an integer >= 0, "uniform:A-B" or a mapping {rounds: weight} (got 'soon')
    """

    values: tuple[int, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        ok = len(self.values) == len(self.weights) and len(self.values) > 0
        ok = ok and all(v >= 0 for v in self.values) and all(w >= 0 for w in self.weights)
        if not ok or not math.isclose(sum(self.weights), 1.0):
            raise ValueError("delay values must be >= 0 with weights summing to 1")

    @property
    def largest(self) -> int:
        return max(self.values)

    @property
    def constant(self) -> bool:
        return len(self.values) == 1

    def draw(self, rng: np.random.Generator) -> int:
        """One hop's extra rounds.

        Parameters
        ----------
        rng : numpy.random.Generator
            The network's stream (not drawn from for a constant delay).

        Returns
        -------
        int
            One of :attr:`values`, with probability its weight.

        Examples
        --------
        >>> DelayModel.parse("uniform:2-3").draw(np.random.default_rng(0)) in (2, 3)
        True
        """
        if self.constant:
            return self.values[0]
        return int(self.values[int(rng.choice(len(self.values), p=self.weights))])

    @classmethod
    def parse(cls, spec: Any) -> DelayModel:
        """The delay model of the ``delay`` option (class docstring).

        Parameters
        ----------
        spec : int, str or mapping
            An integer ``>= 0``, ``"uniform:A-B"`` with ``0 <= A <= B``, or a
            non-empty mapping ``{rounds: weight}`` with integer rounds
            ``>= 0`` (or their decimal strings) and finite weights ``>= 0``
            summing to more than 0.

        Returns
        -------
        DelayModel

        Raises
        ------
        OptionError
            For anything else, naming ``delay``.
        """
        bad = OptionError(
            'expected an integer >= 0, "uniform:A-B" or a mapping {rounds: weight}',
            key="delay",
            value=spec,
        )
        if _count(spec):
            return cls((int(spec),), (1.0,))
        if isinstance(spec, str):
            kind, _, rest = spec.partition(":")
            low, _, high = rest.partition("-")
            if kind.strip() != "uniform" or not (low.strip().isdigit() and high.strip().isdigit()):
                raise bad
            a, b = int(low), int(high)
            if a > b:
                raise bad
            n = b - a + 1
            return cls(tuple(range(a, b + 1)), (1.0 / n,) * n)
        if isinstance(spec, Mapping) and spec:
            items = sorted(spec.items(), key=lambda kv: str(kv[0]))
            values, weights = [], []
            for key, weight in items:
                rounds = int(key) if isinstance(key, str) and key.strip().isdigit() else key
                ok_w = isinstance(weight, (int, float)) and not isinstance(weight, bool)
                if not _count(rounds) or not ok_w or not math.isfinite(weight) or weight < 0:
                    raise bad
                values.append(int(rounds))
                weights.append(float(weight))
            total = sum(weights)
            if total <= 0:
                raise bad
            order = np.argsort(values)
            return cls(tuple(values[i] for i in order), tuple(weights[i] / total for i in order))
        raise bad

    def describe(self) -> str:
        """The model in words, as the ``delay`` option would spell it where it can.

        Returns
        -------
        str
            ``"d"``, ``"uniform:A-B"`` or ``"v: w, ..."`` (weights to 3 digits).

        Examples
        --------
        >>> [DelayModel.parse(d).describe() for d in (1, "uniform:0-2", {0: 3, 4: 1})]
        ['1', 'uniform:0-2', '0: 0.75, 4: 0.25']
        """
        if self.constant:
            return str(self.values[0])
        if all(math.isclose(w, self.weights[0]) for w in self.weights) and list(
            self.values
        ) == list(range(self.values[0], self.values[-1] + 1)):
            return f"uniform:{self.values[0]}-{self.values[-1]}"
        return ", ".join(f"{v}: {w:.3g}" for v, w in zip(self.values, self.weights))


def _count(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x >= 0


def check_loss(loss: Any) -> float:
    """A probability in ``[0, 1]``, else an :class:`OptionError` naming ``loss``.

    Parameters
    ----------
    loss : object
        The ``loss`` option: a finite real number (not a bool).

    Returns
    -------
    float

    Raises
    ------
    OptionError
        When ``loss`` is not a number in ``[0, 1]``.

    Examples
    --------
    >>> check_loss(0), check_loss(0.25)
    (0.0, 0.25)
    >>> check_loss(1.5)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: loss: expected a probability in [0, 1] (got 1.5)
    """
    ok = isinstance(loss, (int, float, np.floating, np.integer)) and not isinstance(loss, bool)
    if not ok or not math.isfinite(loss) or not 0 <= loss <= 1:
        raise OptionError("expected a probability in [0, 1]", key="loss", value=loss)
    return float(loss)


@dataclass(frozen=True, eq=False)
class Topology:
    """The communication graph and every origin's broadcast tree.

    Attributes
    ----------
    neighbors : tuple of tuple of int
        The agents each agent reaches in one hop.
    children : (K, K) tuple of tuples
        ``children[origin][k]``: whom ``k`` relays ``origin``'s messages to.
    rule : str
        How the graph was chosen (for reports).

    Examples
    --------
    Three agents on a line, every one linked to every other:

    >>> t = Topology(((1, 2), (0, 2), (0, 1)), (((1, 2), (), ()), ((), (0, 2), ()),
    ...     ((), (), (0, 1))), "complete")
    >>> t.num_agents, t.num_links, t.diameter
    (3, 3, 1)
    """

    neighbors: tuple[tuple[int, ...], ...]
    children: tuple[tuple[tuple[int, ...], ...], ...]
    rule: str

    @property
    def num_agents(self) -> int:
        return len(self.neighbors)

    @property
    def num_links(self) -> int:
        return sum(len(n) for n in self.neighbors) // 2

    @property
    def diameter(self) -> int:
        return max(
            (len(_bfs_levels(self.neighbors, o)) - 1 for o in range(self.num_agents)), default=0
        )


def _bfs_levels(neighbors, origin: int) -> list[list[int]]:
    seen, level, levels = {origin}, [origin], []
    while level:
        levels.append(level)
        nxt = []
        for u in level:
            for v in neighbors[u]:
                if v not in seen:
                    seen.add(v)
                    nxt.append(v)
        level = sorted(nxt)
    return levels


def _trees(neighbors) -> tuple[tuple[tuple[int, ...], ...], ...]:
    k_all = len(neighbors)
    out = []
    for origin in range(k_all):
        parent = {origin: -1}
        queue = deque([origin])
        while queue:
            u = queue.popleft()
            for v in sorted(neighbors[u]):
                if v not in parent:
                    parent[v] = u
                    queue.append(v)
        kids: list[list[int]] = [[] for _ in range(k_all)]
        for v, p in parent.items():
            if p >= 0:
                kids[p].append(v)
        out.append(tuple(tuple(sorted(c)) for c in kids))
    return tuple(out)


def topology(scenario: Scenario) -> Topology:
    """The communication graph of ``scenario``'s start positions (module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its start positions and communication windows (the largest window
        ``distance`` is the range).

    Returns
    -------
    Topology
        The range graph of the starts, or the complete graph when the
        scenario has no communication window or the range graph is
        disconnected (``rule`` says which).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(5, 1), agents=(Agent("a", (0, 0), (0, 0)),
    ...     Agent("b", (2, 0), (2, 0)), Agent("c", (4, 0), (4, 0))),
    ...     communication=(CommunicationWindow(0, None, ((0, 1), (1, 2)), 2.0),))
    >>> t = topology(s)
    >>> t.neighbors, t.children[0], t.diameter
    (((1,), (0, 2), (1,)), ((1,), (2,), ()), 2)
    """
    k_all = scenario.num_agents
    complete = tuple(tuple(l for l in range(k_all) if l != k) for k in range(k_all))
    if not scenario.communication:
        return Topology(complete, _trees(complete), "complete (no communication constraint)")
    reach = max(w.distance for w in scenario.communication)
    starts = np.asarray(scenario.starts, dtype=float)
    d = np.hypot(*(starts[:, None, :] - starts[None, :, :]).transpose(2, 0, 1))
    near = tuple(
        tuple(l for l in range(k_all) if l != k and d[k, l] <= reach + 1e-9) for k in range(k_all)
    )
    if sum(len(level) for level in _bfs_levels(near, 0)) < k_all:  # disconnected
        return Topology(
            complete, _trees(complete), f"complete (the range-{reach:g} graph is disconnected)"
        )
    return Topology(near, _trees(near), f"start positions within {reach:g}")


@dataclass
class Tally:
    """Hop transmissions: ``sent = delivered + lost + in_flight``, and bytes sent.

    Attributes
    ----------
    sent : int
        Hop transmissions handed to the network (default 0).
    delivered : int
        Those read by their receiver.
    lost : int
        Those dropped (``loss``).
    bytes : int
        The payload bytes of every transmission sent (lost ones included).

    Examples
    --------
    >>> Tally(sent=5, delivered=3, lost=1, bytes=120).in_flight
    1
    """

    sent: int = 0
    delivered: int = 0
    lost: int = 0
    bytes: int = 0

    @property
    def in_flight(self) -> int:
        return self.sent - self.delivered - self.lost

    def to_dict(self) -> dict[str, int]:
        """The counts as a plain dict (``extra["messages"]``), ``in_flight`` included.

        Returns
        -------
        dict of str to int
            ``sent``, ``delivered``, ``lost``, ``in_flight`` and ``bytes``.

        Examples
        --------
        >>> Tally(sent=2, delivered=1).to_dict()
        {'sent': 2, 'delivered': 1, 'lost': 0, 'in_flight': 1, 'bytes': 0}
        """
        return {
            "sent": self.sent,
            "delivered": self.delivered,
            "lost": self.lost,
            "in_flight": self.in_flight,
            "bytes": self.bytes,
        }


@dataclass
class Network:
    """The lossy, delayed links: hop transmissions in flight, seeded draws, the tally.

    The backends call :meth:`send` for every hop transmission of a round, in
    agent order and, per agent, in the order the agent produced them, then
    :meth:`deliver` per agent at the start of the next rounds: the same seed
    gives the same losses and delays in either backend.

    Attributes
    ----------
    topology : Topology
        Who may send to whom (a send over a missing link is refused).
    loss : float
        Probability that a hop transmission is lost, in ``[0, 1]``.
    delay : DelayModel
        Extra rounds per hop.
    seed : int
        Seeds the network's own stream of draws (losses and delays).
    tally : Tally
        The counts so far (default: a new, empty one).

    Examples
    --------
    >>> net = Network(Topology(((1,), (0,)), (((1,), ()), ((), (0,))), "complete"),
    ...     loss=0.0, delay=DelayModel.parse(1), seed=0)
    >>> net.send(0, 0, 1, b"hello")
    >>> net.deliver(1, 1), net.deliver(2, 1), net.tally.to_dict()["delivered"]
    ([], [b'hello'], 1)
    """

    topology: Topology
    loss: float
    delay: DelayModel
    seed: int
    tally: Tally = field(default_factory=Tally)

    def __post_init__(self) -> None:
        # A stream of its own: the network's draws do not shift the agents'.
        self._rng = np.random.default_rng([int(self.seed), 1])
        self._queue: dict[int, list[tuple[int, int, bytes]]] = {}
        self._order = 0

    def send(self, now: int, src: int, dst: int, payload: bytes) -> None:
        """One hop transmission from ``src`` to its neighbour ``dst`` in round ``now``.

        Counted in the tally; lost with probability ``loss``, otherwise due
        at ``dst`` in round ``now + 1 + delay`` (a fresh draw).

        Parameters
        ----------
        now : int
            The current round.
        src, dst : int
            Sender and receiver, linked in the topology.
        payload : bytes
            The message.

        Raises
        ------
        ValueError
            When ``dst`` is not a neighbour of ``src``.

        Examples
        --------
        See :class:`Network`.
        """
        if dst not in self.topology.neighbors[src]:
            raise ValueError(f"agent {src} has no link to agent {dst}")
        self.tally.sent += 1
        self.tally.bytes += len(payload)
        if self.loss > 0 and self._rng.random() < self.loss:
            self.tally.lost += 1
            return
        due = now + 1 + self.delay.draw(self._rng)
        self._queue.setdefault(due, []).append((dst, self._order, payload))
        self._order += 1

    def deliver(self, now: int, dst: int) -> list[bytes]:
        """The payloads due at ``dst`` in round ``now``, in the order they were sent.

        They are removed from the queue and counted as delivered.

        Parameters
        ----------
        now : int
            The current round.
        dst : int
            The receiver.

        Returns
        -------
        list of bytes
            Empty when nothing is due.

        Examples
        --------
        See :class:`Network`.
        """
        due = self._queue.get(now)
        if not due:
            return []
        mine = [p for d, _, p in due if d == dst]
        if mine:
            self._queue[now] = [e for e in due if e[0] != dst]
            self.tally.delivered += len(mine)
        return mine

    def drop_before(self, now: int) -> None:
        """Forget rounds before ``now`` (every agent has read them).

        Parameters
        ----------
        now : int
            The first round kept.

        Raises
        ------
        RuntimeError
            When a forgotten round still holds a payload (a backend that
            skipped a delivery).

        Examples
        --------
        >>> net = Network(Topology(((1,), (0,)), (((1,), ()), ((), (0,))), "complete"),
        ...     loss=0.0, delay=DelayModel.parse(0), seed=0)
        >>> net.send(0, 0, 1, b"x"); net.drop_before(2)
        Traceback (most recent call last):
        ...
        RuntimeError: undelivered messages due in round 1
        """
        for r in [r for r in self._queue if r < now]:
            if self._queue[r]:
                raise RuntimeError(f"undelivered messages due in round {r}")
            del self._queue[r]
