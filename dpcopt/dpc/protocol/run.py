"""``execution="distributed"``: build the agents and the network, run a backend, report honestly."""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

from dpcopt.dpc.loop import COST_TOLERANCE, path_costs
from dpcopt.dpc.options import Settings, check_count
from dpcopt.dpc.penalties import pair_violations, penalty_model
from dpcopt.dpc.protocol.agent import Agent, Report
from dpcopt.dpc.protocol.network import DelayModel, Network, check_loss, topology
from dpcopt.errors import OptionError
from dpcopt.graph import TimeExpandedGraph
from dpcopt.result import Outcome
from dpcopt.scenario import Scenario
from dpcopt.single import independent_paths

__all__ = [
    "BACKENDS",
    "EXECUTIONS",
    "NETWORK_DEFAULTS",
    "NetworkOptions",
    "check_execution",
    "solve_distributed",
    "resend_period",
]

BACKENDS = ("simulated", "processes")
EXECUTIONS = ("centralized", "distributed")
NETWORK_DEFAULTS = {"loss": 0.0, "delay": 0, "max_rounds": 500, "backend": "simulated"}
"""The defaults of :func:`dpcopt.dpc.solve_dpc`'s network options (keep them in step)."""


class NetworkOptions:
    """The validated network options: ``loss``, ``delay``, ``max_rounds``, ``backend``.

    Parameters
    ----------
    loss : float
        Probability that a hop transmission is lost, in ``[0, 1]``
        (:func:`~dpcopt.dpc.protocol.network.check_loss`).
    delay : int, str or mapping
        The ``delay`` option (:meth:`~dpcopt.dpc.protocol.network.DelayModel.parse`).
    max_rounds : int
        The most rounds, ``>= 1``.
    backend : {"simulated", "processes"}
        Where the agents run (:data:`BACKENDS`).

    Attributes
    ----------
    loss : float
    delay : DelayModel
    max_rounds : int
    backend : str

    Raises
    ------
    OptionError
        Naming the first bad option.

    Examples
    --------
    >>> net = NetworkOptions(0.1, "uniform:0-2", 100, "simulated")
    >>> net.loss, net.delay.values, net.max_rounds
    (0.1, (0, 1, 2), 100)
    >>> NetworkOptions(0.1, 0, 100, "threads")
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: backend: expected one of simulated, processes (got 'threads')
    """

    def __init__(self, loss: Any, delay: Any, max_rounds: Any, backend: Any) -> None:
        self.loss = check_loss(loss)
        self.delay = DelayModel.parse(delay)
        check_count(max_rounds, "max_rounds", minimum=1)
        self.max_rounds = int(max_rounds)
        if backend not in BACKENDS:
            raise OptionError(
                f"expected one of {', '.join(BACKENDS)}", key="backend", value=backend
            )
        self.backend = backend


def check_execution(execution: Any, **network: Any) -> NetworkOptions | None:
    """The checked network options for ``distributed``, None for ``centralized``.

    Parameters
    ----------
    execution : {"centralized", "distributed"}
        The ``execution`` option of :func:`dpcopt.dpc.solve_dpc`.
    **network
        ``loss``, ``delay``, ``max_rounds`` and ``backend``: exactly the
        keys of :data:`NETWORK_DEFAULTS`.

    Returns
    -------
    NetworkOptions or None
        The options, or None under ``centralized``.

    Raises
    ------
    OptionError
        For an unknown ``execution``, a bad network option, or a network
        option set away from its default under ``centralized`` (it would be ignored).

    Examples
    --------
    >>> check_execution("centralized", **NETWORK_DEFAULTS) is None
    True
    >>> check_execution("centralized", **{**NETWORK_DEFAULTS, "loss": 0.2})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: loss: only with execution=distributed (got 0.2)
    """
    if not isinstance(execution, str) or execution not in EXECUTIONS:
        raise OptionError(
            f"expected one of {', '.join(EXECUTIONS)}", key="execution", value=execution
        )
    if execution == "distributed":
        return NetworkOptions(**network)
    for key, value in network.items():
        if isinstance(value, bool) or value != NETWORK_DEFAULTS[key]:
            raise OptionError("only with execution=distributed", key=key, value=value)
    return None


def resend_period(diameter: int, largest_delay: int) -> int:
    """Quiet rounds before an agent re-broadcasts: twice the slowest trip across the graph, plus 2.

    An agent's timer, as a deployment sets its timeout from the links'
    nominal latency: a message crosses at most ``diameter`` hops of at most
    ``1 + largest_delay`` rounds each.

    Parameters
    ----------
    diameter : int
        Hops of the longest shortest path of the communication graph (taken
        as at least 1).
    largest_delay : int
        The largest extra rounds a hop may take.

    Returns
    -------
    int
        ``2 * max(1, diameter) * (1 + largest_delay) + 2``.

    Examples
    --------
    >>> resend_period(1, 0), resend_period(3, 2)
    (4, 20)
    """
    return 2 * max(1, diameter) * (1 + largest_delay) + 2


class _Observer:
    """Watches the agents' telemetry: the history, every path version, the latest consistent plan."""

    def __init__(self, scenario: Scenario, horizon: int, network: Network, clock, bar) -> None:
        self.model = penalty_model(scenario, horizon)
        graph = self.model.graph
        self.goals = graph.nodes(scenario.goals)
        self.rule = scenario.cost
        self.network, self.clock, self.bar = network, clock, bar
        k_all = scenario.num_agents
        self.paths: list[dict[int, np.ndarray]] = [{} for _ in range(k_all)]
        self.current = [0] * k_all
        self.measures = (0.0, 0.0, 0)
        self.best_cost: float | None = None  # cheapest valid assembled plan so far
        self.history: list[dict[str, Any]] = []
        self.consistent: tuple[int, int, tuple[int, ...]] | None = None  # round, agent, vector
        self.agreed: tuple[int, ...] | None = None
        self.timed_out = False

    def __call__(self, now: int, reports: list[Report]) -> bool:
        max_weight, acted, announced, decided, changed = 0.0, 0, 0, 0, False
        for k, (version, path, announce, done, weight, act) in enumerate(reports):
            if path is not None:
                self.paths[k].setdefault(version, np.asarray(path, dtype=np.int64))
                self.current[k] = version
                changed = True
            max_weight = max(max_weight, weight)
            acted += bool(act)
            if announce is not None:
                announced += 1
                self.consistent = (now, k, tuple(announce))
            decided += bool(done)
        if changed:  # the plan's measures change only when a path does
            cells = self.plan(tuple(self.current))
            violation = pair_violations(self.model, cells)
            nodes = self.model.graph.nodes(cells)
            self.measures = (
                float(path_costs(self.model, nodes, self.goals, self.rule).sum()),
                float(violation.sum()) / 2.0,
                int(np.count_nonzero(np.triu(violation.any(axis=2), 1))),
            )
        cost, total, pairs = self.measures
        valid = total <= 0.0  # the penalty model's check, as the centralised loop's records
        if valid and (self.best_cost is None or cost < self.best_cost):
            self.best_cost = cost
        t = self.network.tally
        self.history.append(
            {
                "iteration": now,
                "round": now,
                "phase": "protocol",
                "horizon": self.model.horizon,
                "cost": cost,
                "violation": total,
                "violated_pairs": pairs,
                "max_weight": max_weight,
                "replanned": acted,
                "announced": announced,
                "decided": decided,
                "sent": t.sent,
                "delivered": t.delivered,
                "lost": t.lost,
                "bytes": t.bytes,
                "time": self.clock(),
                "cpu_time": self.clock.cpu(),
                "valid": valid,
                "best_cost": self.best_cost,
            }
        )
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(cost=f"{cost:.6g}", decided=f"{decided}/{len(reports)}")
        if decided == len(reports):
            vectors = {tuple(r[2]) for r in reports}
            if len(vectors) != 1:  # the safety argument in agent.py says this cannot happen
                raise RuntimeError(f"agents decided on different plans: {sorted(vectors)}")
            self.agreed = vectors.pop()
            return True
        if self.clock.expired():
            self.timed_out = True
            return True
        return False

    def plan(self, vector: tuple[int, ...]) -> np.ndarray:
        return np.stack([self.paths[k][v] for k, v in enumerate(vector)])


class _Clock:
    def __init__(self, time_limit: float | None) -> None:
        from dpcopt.deadline import Deadline

        self._deadline = Deadline(time_limit)
        self._cpu_start = time.process_time()

    def __call__(self) -> float:
        return self._deadline.elapsed()

    def cpu(self) -> float:
        # This process only: with the processes backend the agents' CPU is spent elsewhere.
        return time.process_time() - self._cpu_start

    def expired(self) -> bool:
        return self._deadline.expired()


def solve_distributed(
    scenario: Scenario,
    settings: Settings,
    horizon: int,
    tegs: tuple[TimeExpandedGraph, ...],
    net: NetworkOptions,
    *,
    time_limit: float | None = None,
    progress: bool = False,
) -> Outcome:
    """Run DPC as a message-passing protocol at ``horizon`` (see ``docs/dpc.md``).

    The agents (:class:`~dpcopt.dpc.protocol.agent.Agent`) talk over the
    graph of the start positions (:func:`~dpcopt.dpc.protocol.network.topology`)
    and re-broadcast after :func:`resend_period` quiet rounds; the run stops
    when every agent has decided, after ``net.max_rounds`` rounds, or at the
    time limit (checked once per round). The lower bound is the sum of the
    agents' own cheapest costs.

    Parameters
    ----------
    scenario : Scenario
        The mission, known to every agent.
    settings : Settings
        The DPC options (those the agents use: ``step``, ``increment``,
        ``scope``, ``avoid``, ``jitter``, ``inertia``, ``improve``,
        ``max_improve_sweeps``; ``seed`` also seeds the network).
    horizon : int
        The horizon, not extended.
    tegs : tuple of TimeExpandedGraph
        Every agent's time-expanded graph at ``horizon`` (for the bound).
    net : NetworkOptions
        Loss, delay, the most rounds and the backend.
    time_limit : float, optional
        Seconds (default: none).
    progress : bool
        A progress bar over the rounds on stderr (default False).

    Returns
    -------
    Outcome
        ``feasible``/``optimal`` only when every agent decided on the same
        announced plan; otherwise ``unknown`` ("no agreement within N rounds")
        with the latest consistent plan an agent announced, if any.
        ``extra`` has the per-round ``history``, the ``messages`` tally with
        the ``rounds`` run, ``agreed``, the ``network`` used and
        ``protocol_time`` (seconds).

    Raises
    ------
    RuntimeError
        When agents decide on different plans (the protocol's safety
        argument says that cannot happen) or an agent process fails.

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

    >>> from dpcopt.graph import time_expanded_graphs
    >>> net = check_execution("distributed", **NETWORK_DEFAULTS)
    >>> out = solve_distributed(s, settings, 4, time_expanded_graphs(s, 4), net)
    >>> out.status, out.extra["messages"]["rounds"], out.extra["network"]["graph"]
    ('optimal', 2, 'complete (no communication constraint)')

    """
    from tqdm import tqdm

    clock = _Clock(time_limit)
    _, lower = independent_paths(scenario, tegs)
    topo = topology(scenario)
    resend = resend_period(topo.diameter, net.delay.largest)
    network = Network(topo, net.loss, net.delay, settings.seed)
    bar = tqdm(
        desc="dpc (distributed)", unit="round", file=sys.stderr, disable=not progress, leave=False
    )
    observer = _Observer(scenario, horizon, network, clock, bar)
    start = time.perf_counter()
    try:
        if net.backend == "simulated":
            from dpcopt.dpc.protocol.simulated import run_simulated

            agents = [
                Agent(scenario, k, horizon, settings, topo, resend=resend)
                for k in range(scenario.num_agents)
            ]
            rounds = run_simulated(agents, network, max_rounds=net.max_rounds, observe=observer)
        else:
            from dpcopt.dpc.protocol.processes import run_processes

            rounds = run_processes(
                (scenario, horizon, settings, topo, resend),
                scenario.num_agents,
                network,
                max_rounds=net.max_rounds,
                observe=observer,
            )
    finally:
        bar.close()
    wall = time.perf_counter() - start
    messages = {**network.tally.to_dict(), "rounds": rounds}
    extra: dict[str, Any] = {
        "execution": "distributed",
        "history": observer.history,
        "messages": messages,
        "agreed": observer.agreed is not None,
        "network": {
            "backend": net.backend,
            "graph": topo.rule,
            "links": topo.num_links,
            "diameter": topo.diameter,
            "loss": net.loss,
            "delay": net.delay.describe(),
            "resend": resend,
            "max_rounds": net.max_rounds,
        },
        "horizons": [horizon],
        "seed": settings.seed,
        "protocol_time": wall,
    }
    bound = float(lower.sum())
    traffic = f"{messages['sent']} hop transmissions, {messages['lost']} lost"
    if observer.agreed is not None:
        paths = observer.plan(observer.agreed)
        costs = _costs(observer, paths)
        extra["agent_costs"] = costs.tolist()
        cost = float(costs.sum())
        status = "optimal" if cost <= bound + COST_TOLERANCE * max(1.0, bound) else "feasible"
        return Outcome(
            status,
            paths=paths,
            lower_bound=bound,
            horizon=horizon,
            message=f"the agents agreed on a valid plan in {rounds} rounds ({traffic})",
            extra=extra,
            bound_source="independent",
        )
    stop = f"the time limit, after {rounds} rounds" if observer.timed_out else f"{rounds} rounds"
    message = f"no agreement within {stop} ({traffic})"
    paths = None
    if observer.consistent is not None:
        when, who, vector = observer.consistent
        paths = observer.plan(vector)
        extra["agent_costs"] = _costs(observer, paths).tolist()
        extra["consistent"] = {
            "round": when,
            "agent": scenario.agent_names[who],
            "vector": list(vector),
        }
        message += (
            f"; returned the latest consistent plan, announced by {scenario.agent_names[who]!r}"
            f" in round {when}"
        )
    else:
        message += "; no agent heard a consistent, violation-free plan from everyone"
    return Outcome(
        "unknown",
        paths=paths,
        lower_bound=bound,
        horizon=horizon,
        message=message,
        extra=extra,
        bound_source="independent",
    )


def _costs(observer: _Observer, paths: np.ndarray) -> np.ndarray:
    nodes = observer.model.graph.nodes(paths)
    return path_costs(observer.model, nodes, observer.goals, observer.rule)
