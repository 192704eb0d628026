"""Distributed DPC as a message-passing protocol (``dpc`` with ``execution="distributed"``).

Modules: :mod:`~dpcopt.dpc.protocol.agent` (one agent: its path, its weights,
its view of the others), :mod:`~dpcopt.dpc.protocol.messages` (the state
message and its bytes), :mod:`~dpcopt.dpc.protocol.network` (the communication
graph, relaying, loss, delay and the tally),
:mod:`~dpcopt.dpc.protocol.simulated` (deterministic rounds in one process),
:mod:`~dpcopt.dpc.protocol.processes` (one OS process per agent) and
:mod:`~dpcopt.dpc.protocol.run` (:func:`solve_distributed`, the outcome).
See the section "Distributed execution" of ``docs/dpc.md``.
"""

from dpcopt.dpc.protocol.run import BACKENDS, solve_distributed

__all__ = ["solve_distributed", "BACKENDS"]
