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

    Returns the last round run.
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
