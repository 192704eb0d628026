"""The in-process backend: deterministic discrete-event rounds (the default, for studies and tests).

Round 0: every agent plans alone and broadcasts. Round ``r >= 1``: every agent,
in index order, reads what the network delivers to it in round ``r`` and acts;
then its hop transmissions go to the network, in agent order. Nothing an agent
sends in round ``r`` can arrive before round ``r + 1``, so the order in which
agents step within a round does not matter: all act on what they heard before.
The agents' coins and the network's draws come from seeded streams of their
own, so the same seed gives the same run, message for message.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from dpcopt.dpc.protocol.agent import Agent, Report
from dpcopt.dpc.protocol.network import Network

__all__ = ["run_simulated"]


def run_simulated(
    agents: Sequence[Agent],
    network: Network,
    *,
    max_rounds: int,
    observe: Callable[[int, list[Report]], bool],
) -> int:
    """Run rounds until ``observe(round, reports)`` returns True or ``max_rounds`` pass.

    Parameters
    ----------
    agents : sequence of Agent
        Agent ``k`` at index ``k``, not started yet.
    network : Network
        The links; its tally counts the run.
    max_rounds : int
        The most rounds after round 0.
    observe : callable
        ``observe(round, reports)``, called after round 0 and after every
        round with every agent's :meth:`~dpcopt.dpc.protocol.agent.Agent.report`;
        True stops the run.

    Returns
    -------
    int
        The last round run (``max_rounds`` when ``observe`` never stopped it).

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

    >>> from dpcopt.dpc.protocol.agent import Agent
    >>> from dpcopt.dpc.protocol.network import DelayModel, Network
    >>> topo = topology(s)
    >>> agents = [Agent(s, k, 4, settings, topo, resend=4) for k in range(2)]
    >>> net = Network(topo, 0.0, DelayModel.parse(0), seed=0)
    >>> run_simulated(agents, net, max_rounds=20, observe=lambda now, r: all(x[3] for x in r))
    2
    """
    for k, agent in enumerate(agents):
        for dst, raw in agent.start(0):
            network.send(0, k, dst, raw)
    if observe(0, [a.report() for a in agents]):
        return 0
    for now in range(1, max_rounds + 1):
        outs = [agent.step(now, network.deliver(now, k)) for k, agent in enumerate(agents)]
        network.drop_before(now + 1)
        for k, out in enumerate(outs):
            for dst, raw in out:
                network.send(now, k, dst, raw)
        if observe(now, [a.report() for a in agents]):
            return now
    return max_rounds
