"""The multi-process backend: one OS process per agent, real messages through pipes.

Each agent process receives its mission (scenario, index, options, graph) as
one pickled message over its pipe and builds its own :class:`Agent`; from then
on it only ever receives bytes (the payloads the network delivers to it) and
returns bytes (the hop transmissions it wants sent), so nothing is shared but
what the links carry. The parent process is the network: it applies loss and
delay with the same :class:`~dpcopt.dpc.protocol.network.Network` as the
simulated backend, routes the payloads, and keeps the rounds in lockstep (a
round ends when every agent has answered). Agents compute their rounds in
parallel. Besides its transmissions, each agent returns a telemetry
:data:`~dpcopt.dpc.protocol.agent.Report` for the observer (history, final
plan); that channel is not part of the protocol and is not counted.

Same seed, same run: the network sees the agents' transmissions in the same
order as in the simulated backend, so both backends give identical runs.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import traceback
from collections.abc import Callable
from typing import Any

from dpcopt.dpc.protocol.agent import Agent, Report
from dpcopt.dpc.protocol.network import Network

__all__ = ["run_processes"]


def _agent_process(conn: Any) -> None:
    """An agent's main loop: ``start``, ``step`` and ``stop`` commands over ``conn``."""
    agent = None
    try:
        while True:
            cmd = conn.recv()
            if cmd[0] == "init":
                scenario, k, horizon, settings, topology, resend = cmd[1]
                agent = Agent(scenario, k, horizon, settings, topology, resend=resend)
                conn.send(("ok", None))
            elif cmd[0] == "start":
                out = agent.start(0)
                conn.send(("ok", (out, agent.report())))
            elif cmd[0] == "step":
                out = agent.step(cmd[1], cmd[2])
                conn.send(("ok", (out, agent.report())))
            else:
                break
    except (EOFError, KeyboardInterrupt):
        pass
    except Exception:  # noqa: BLE001 - the parent re-raises it with the traceback
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def _context() -> Any:
    # fork starts 20 agents in well under a second; spawn would re-import numpy in each.
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


def run_processes(
    mission: tuple[Any, int, Any, Any, int],
    num_agents: int,
    network: Network,
    *,
    max_rounds: int,
    observe: Callable[[int, list[Report]], bool],
) -> int:
    """Run the protocol with one process per agent; returns the last round run.

    The processes are started (``fork`` where available) and always stopped
    on return; the scenario is sent without its ``control`` section.

    Parameters
    ----------
    mission : tuple
        ``(scenario, horizon, settings, topology, resend)``, sent to every
        agent process with its index (the arguments of
        :class:`~dpcopt.dpc.protocol.agent.Agent`).
    num_agents : int
        How many agent processes (the scenario's agents).
    network : Network
        The links, applied in this (the parent) process.
    max_rounds : int
        The most rounds after round 0.
    observe : callable
        ``observe(round, reports)`` as in
        :func:`~dpcopt.dpc.protocol.simulated.run_simulated`; True stops the run.

    Returns
    -------
    int
        The last round run (``max_rounds`` when ``observe`` never stopped it).

    Raises
    ------
    RuntimeError
        When an agent process fails (with its traceback).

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

    >>> from dpcopt.dpc.protocol.network import DelayModel, Network
    >>> topo = topology(s)
    >>> net = Network(topo, 0.0, DelayModel.parse(0), seed=0)
    >>> run_processes((s, 4, settings, topo, 4), 2, net, max_rounds=20,
    ...     observe=lambda now, r: all(x[3] for x in r)), net.tally.sent
    (2, 6)
    """
    scenario, horizon, settings, topology, resend = mission
    # The control section (a read-only mapping, which pickle refuses) is not the planners' business.
    scenario = dataclasses.replace(scenario, control=None)
    ctx = _context()
    pipes, procs = [], []
    try:
        for _ in range(num_agents):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_agent_process, args=(child,), daemon=True)
            proc.start()
            child.close()
            pipes.append(parent)
            procs.append(proc)
        for k, pipe in enumerate(pipes):
            pipe.send(("init", (scenario, k, horizon, settings, topology, resend)))
        _gather(pipes)
        for pipe in pipes:
            pipe.send(("start",))
        answers = _gather(pipes)
        _route(network, 0, answers)
        if observe(0, [a[1] for a in answers]):
            return 0
        for now in range(1, max_rounds + 1):
            for k, pipe in enumerate(pipes):
                pipe.send(("step", now, network.deliver(now, k)))
            answers = _gather(pipes)
            network.drop_before(now + 1)
            _route(network, now, answers)
            if observe(now, [a[1] for a in answers]):
                return now
        return max_rounds
    finally:
        for pipe in pipes:
            try:
                pipe.send(("stop",))
            except (BrokenPipeError, OSError):
                pass
            pipe.close()
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
                proc.join()


def _gather(pipes: list[Any]) -> list[Any]:
    answers = []
    for k, pipe in enumerate(pipes):
        kind, value = pipe.recv()
        if kind == "error":
            raise RuntimeError(f"agent process {k} failed:\n{value}")
        answers.append(value)
    return answers


def _route(network: Network, now: int, answers: list[Any]) -> None:
    for k, (out, _) in enumerate(answers):
        for dst, raw in out:
            network.send(now, k, dst, raw)
