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

    ``mission`` is ``(scenario, horizon, settings, topology, resend)``, sent to
    every agent process with its index.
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
