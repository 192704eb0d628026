"""Topology files: :func:`load_topology` reads one, :func:`topology_from_mapping` parses it.

A file (YAML or JSON, read by :func:`load_topology`)::

    agents: [leader, f1, f2]
    edges:                    # [k, l, w]: a_kl = w > 0 (k uses l's information)
      - [f1, leader, 1.0]     # [k, l] is short for [k, l, 1]
      - [f2, f1, 0.5]

or, for a switching topology, instead of ``edges``::

    schedule:                 # windows [from, to], inclusive, in the caller's time unit
      - {from: 0,  to: 9,  edges: [[f1, leader, 1], [f2, leader, 1]]}
      - {from: 10, to: 20, edges: [[f1, leader, 1], [f2, f1, 1]]}

Every bad value raises :class:`~dpcopt.errors.InputError` naming the file,
the key and the value. This module builds on :mod:`dpcopt.formation.topology`
(which does not import it back).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dpcopt.errors import InputError
from dpcopt.formation.topology import (
    SwitchingTopology,
    Topology,
    _agent_index,
    _check_agents,
    _time,
)
from dpcopt.loading import read_structured

__all__ = ["topology_from_mapping", "load_topology"]

_TOP_KEYS = {"agents", "edges", "schedule"}
_WINDOW_KEYS = {"from", "to", "edges"}


def _edges_to_adjacency(
    agents: tuple[str, ...], edges: Any, *, file: str | None, key: str
) -> np.ndarray:
    if isinstance(edges, (str, bytes, Mapping)) or not isinstance(edges, Sequence):
        raise InputError("expected a list of [k, l, w]", file=file, key=key, value=edges)
    a = np.zeros((len(agents), len(agents)))
    for i, edge in enumerate(edges):
        ekey = f"{key}[{i}]"
        if (
            isinstance(edge, (str, bytes, Mapping))
            or not isinstance(edge, Sequence)
            or len(edge) not in (2, 3)
        ):
            raise InputError("expected [k, l, w] or [k, l]", file=file, key=ekey, value=edge)
        if not all(isinstance(e, str) for e in edge[:2]):
            raise InputError("expected agent names", file=file, key=ekey, value=list(edge))
        k = _agent_index(agents, edge[0], key=f"{ekey}[0]", file=file)
        l = _agent_index(agents, edge[1], key=f"{ekey}[1]", file=file)
        if k == l:
            raise InputError("self-loop (k == l)", file=file, key=ekey, value=list(edge))
        w = edge[2] if len(edge) == 3 else 1.0
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w <= 0:
            raise InputError("expected a finite weight > 0", file=file, key=f"{ekey}[2]", value=w)
        if a[k, l] != 0:
            raise InputError("duplicate edge", file=file, key=ekey, value=list(edge))
        a[k, l] = float(w)
    return a


def _reject_unknown(data: Mapping, allowed: set[str], *, file: str | None, key: str | None) -> None:
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        where = f"{key}.{unknown[0]}" if key else unknown[0]
        raise InputError(
            f"unknown key (expected {', '.join(sorted(allowed))})",
            file=file,
            key=where,
            value=unknown[0],
        )


def topology_from_mapping(
    data: Mapping[str, Any], *, file: str | None = None
) -> Topology | SwitchingTopology:
    """Build a topology from the parsed file contents (see the module docstring).

    Parameters
    ----------
    data : Mapping
        ``agents`` and exactly one of ``edges`` or ``schedule``; no other keys.
    file : str or None, default None
        The file the data came from, named in errors.

    Returns
    -------
    Topology or SwitchingTopology
        A :class:`Topology` for ``edges``, a :class:`SwitchingTopology` for
        ``schedule`` (times as given, ``to`` finite).

    Raises
    ------
    InputError
        An unknown or missing key, an unknown agent, a self-loop, a duplicate
        edge, a weight that is not a finite number > 0, or bad window times;
        naming the file, the key (``schedule[1].edges[0][2]``) and the value.

    Examples
    --------
    >>> topology_from_mapping({"agents": ["a", "b"], "edges": [["b", "a", 2]]}).adjacency.tolist()
    [[0.0, 0.0], [2.0, 0.0]]
    >>> topology_from_mapping({"agents": ["a"], "edges": [["a", "z"]]}, file="t.yaml")
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: t.yaml: edges[0][1]: unknown agent (expected one of ['a']) (got 'z')
    """
    if not isinstance(data, Mapping):
        raise InputError(
            "expected a mapping with agents and edges or schedule",
            file=file,
            value=type(data).__name__,
        )
    _reject_unknown(data, _TOP_KEYS, file=file, key=None)
    if "agents" not in data:
        raise InputError("missing key", file=file, key="agents")
    agents = _check_agents(data["agents"], file=file)
    if ("edges" in data) == ("schedule" in data):
        raise InputError(
            "expected exactly one of edges or schedule", file=file, key="edges/schedule"
        )
    if "edges" in data:
        return Topology(agents, _edges_to_adjacency(agents, data["edges"], file=file, key="edges"))
    schedule = data["schedule"]
    if (
        isinstance(schedule, (str, bytes, Mapping))
        or not isinstance(schedule, Sequence)
        or not schedule
    ):
        raise InputError(
            "expected a non-empty list of windows", file=file, key="schedule", value=schedule
        )
    windows = []
    previous_to = -math.inf
    for i, w in enumerate(schedule):
        key = f"schedule[{i}]"
        if not isinstance(w, Mapping):
            raise InputError("expected {from, to, edges}", file=file, key=key, value=w)
        _reject_unknown(w, _WINDOW_KEYS, file=file, key=key)
        for needed in ("from", "to", "edges"):
            if needed not in w:
                raise InputError("missing key", file=file, key=f"{key}.{needed}")
        start = _time(w["from"], f"{key}.from", file=file)
        stop = _time(w["to"], f"{key}.to", file=file)
        if stop < start:
            raise InputError(
                f"ends before it starts at {start:g}", file=file, key=f"{key}.to", value=w["to"]
            )
        if start <= previous_to:
            raise InputError(
                f"overlaps the previous window, which ends at {previous_to:g}",
                file=file,
                key=f"{key}.from",
                value=w["from"],
            )
        previous_to = stop
        adj = _edges_to_adjacency(agents, w["edges"], file=file, key=f"{key}.edges")
        windows.append((start, stop, Topology(agents, adj)))
    return SwitchingTopology(agents, tuple(windows))


def load_topology(path: str | Path) -> Topology | SwitchingTopology:
    """Read a topology file: JSON when it ends in ``.json``, YAML otherwise.

    Syntax errors name the file and line; bad values the file, key and value.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Topology or SwitchingTopology
        As :func:`topology_from_mapping` builds it.

    Raises
    ------
    InputError
        An unreadable file, a syntax error, or a bad value.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "topology.json")
    >>> with open(path, "w") as f:
    ...     _ = f.write('{"agents": ["a", "b"], "edges": [["b", "a"]]}')
    >>> load_topology(path).adjacency.tolist()
    [[0.0, 0.0], [1.0, 0.0]]
    """
    return topology_from_mapping(read_structured(path), file=str(path))
