"""DPC's convergence history: one record per iteration (drawn by :func:`dpcopt.plotting.plot_history`).

Each record (a plain dict, so that it serialises as JSON in ``Result.extra``) has

- ``iteration``: counts the records from 0; a stage (:mod:`dpcopt.dpc.start`)
  records its starting plan, then one record per sweep of best responses, then
  one per improvement sweep;
- ``phase``: ``"start"`` (the prioritized plan, before repair), ``"consensus"``
  (soft constraints, growing weights), ``"improve"`` (hard constraints, only
  valid and cheaper changes accepted) or ``"lns"`` (one per cheaper plan the
  large-neighbourhood search of :mod:`dpcopt.dpc.lns` kept);
- ``horizon``: the horizon the iteration ran at (it grows when DPC extends it);
- ``cost``: the plan's total cost by the scenario's rule;
- ``violation``: the sum of all hinges over pairs and steps (0: a valid plan);
- ``violated_pairs``: how many pairs violate a constraint at some step;
- ``max_weight``: the largest weight ``W[k, l, t]``;
- ``replanned``: how many agents computed a best response;
- ``time``: seconds since the method started;
- ``cpu_time``: CPU seconds of the process since the method started
  (``time.process_time``; below ``time`` on a loaded machine);
- ``valid``: the record's plan has no violation;
- ``best_cost``: the lowest cost of a valid plan so far (``None`` before the
  first), never increasing: the anytime curve, cost against ``time``.

A distributed run (:mod:`dpcopt.dpc.protocol`) records one per round instead,
with ``phase`` ``"protocol"``: ``iteration`` and ``round`` (the round),
``horizon``, ``cost``, ``violation`` and ``violated_pairs`` of the latest
paths, ``max_weight`` (over the agents), ``replanned``, ``announced`` and
``decided`` (agent counts), the tally so far (``sent``, ``delivered``,
``lost``, ``bytes``), ``time``, and ``cpu_time``, ``valid`` and ``best_cost``
as above for the plan assembled from every agent's latest path (``cpu_time``
counts the coordinating process only: with ``backend="processes"`` the agents
run in processes of their own).

Examples
--------
>>> HISTORY_KEYS[:4]
('iteration', 'phase', 'horizon', 'cost')
"""

from __future__ import annotations

__all__ = ["HISTORY_KEYS"]

HISTORY_KEYS = (
    "iteration",
    "phase",
    "horizon",
    "cost",
    "violation",
    "violated_pairs",
    "max_weight",
    "replanned",
    "time",
    "cpu_time",
    "valid",
    "best_cost",
)
