"""How much memory a solve needs, estimated before anything large is allocated.

The cap on map size (4 million cells) is not a cap on memory: the per-step
tables of the methods have ``cells x horizon`` entries per agent. On an open
2000x2000 map with two agents the DP kernel's table of choices alone is
9.3 GiB. :func:`check_memory` refuses such a solve up front (bad input, exit 2)
with the estimate and the option that raises the cap: ``memory_limit`` (GB)
for :func:`dpcopt.solve`, ``--memory-limit GB`` on the command line.

The estimate counts the big arrays of each method, in bytes per entry:

- every method: the grid graph (neighbour and predecessor tables, ``N x M``
  int64) and the hop counts from every start and goal;
- ``independent`` and ``dpc``: the DP kernel's move choices (``tau x N`` int8)
  and its per-step temporaries (``N x M`` float64);
- ``dpc``: each best response's node penalties (``(tau + 1) x N`` float64) and,
  with communication, their distance temporaries; with separation, the edge
  penalties (``tau x N x M`` float64);
- ``milp``, ``lp``: the dense reach tables (``(tau + 1) x N`` bool per agent)
  and about :data:`BYTES_PER_VARIABLE` per model variable (one per edge of
  the pruned time-expanded graphs);
- ``qp``: ``dpc`` (its start plan) plus the reach tables of its bound.

It is an estimate of the peak, good to a factor of about two, meant to tell
a solve that fits from one that cannot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dpcopt.errors import InputError
from dpcopt.scenario import Scenario

__all__ = ["DEFAULT_MEMORY_LIMIT_GB", "MemoryEstimate", "estimate_memory", "check_memory"]

DEFAULT_MEMORY_LIMIT_GB = 4.0
"""The default cap on a solve's estimated memory, in GB (10^9 bytes)."""
BYTES_PER_VARIABLE = 200
"""A MILP/LP variable's share of the model: its column, bounds, cost, and HiGHS's copies."""
GB = 1e9


@dataclass(frozen=True)
class MemoryEstimate:
    """An estimate of a solve's peak memory, with what it was computed from.

    Attributes
    ----------
    method : str
        The method priced.
    bytes : float
        The estimated peak, in bytes.
    cells : int
        The map's free cells ``N``.
    horizon : int
        ``tau``.
    agents : int
        ``K``.

    Examples
    --------
    >>> e = MemoryEstimate("dpc", 2.5e9, 1000, 10, 2)
    >>> e.gigabytes
    2.5
    """

    method: str
    bytes: float
    cells: int
    horizon: int
    agents: int

    @property
    def gigabytes(self) -> float:
        return self.bytes / GB

    def describe(self) -> str:
        """The estimate in words, for error messages.

        Returns
        -------
        str
            The size in GB (3 significant digits) and what it was computed from.

        Examples
        --------
        >>> MemoryEstimate("dpc", 2.5e9, 1000, 10, 2).describe()
        'about 2.5 GB for dpc (1,000 free cells x horizon 10 x 2 agents)'
        """
        return (
            f"about {self.gigabytes:.3g} GB for {self.method}"
            f" ({self.cells:,} free cells x horizon {self.horizon} x {self.agents} agents)"
        )


def estimate_memory(
    scenario: Scenario, method: str, horizon: int, *, graph_nodes: int | None = None
) -> MemoryEstimate:
    """The estimated peak memory of ``method`` on ``scenario`` at ``horizon``.

    Parameters
    ----------
    scenario : Scenario
        The problem (its map, agents, moves and constraints are read).
    method : str
        A method name; unknown methods are priced like ``dpc``.
    horizon : int
        ``tau``.
    graph_nodes : int, optional
        The number of nodes of all agents' pruned time-expanded graphs, when
        known; otherwise the dense ``agents x (horizon + 1) x cells`` bound.
        Used for ``milp`` and ``lp`` only.

    Returns
    -------
    MemoryEstimate

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2000, 2000), agents=(Agent("a", (0, 0), (1999, 1999)),))
    >>> estimate_memory(s, "independent", 2499).gigabytes > 9.3
    True
    """
    n = int(scenario.grid.free.sum())
    m = 1 + int(scenario.moves)
    k = scenario.num_agents
    t = int(horizon)
    cells = scenario.grid.width * scenario.grid.height
    base = 2 * n * m * 8 + cells * 8 + n * 16 + 2 * k * n * 8
    kernel = t * n + 4 * n * m * 8
    dense = k * (t + 1) * n
    nodes = dense if graph_nodes is None else int(graph_nodes)
    if method == "independent":
        total = base + kernel
    elif method in ("milp", "lp"):
        total = base + dense + nodes * m * BYTES_PER_VARIABLE
    else:
        dpc = kernel + (t + 1) * n * 8
        if scenario.has_communication:
            dpc += (t + 1) * n * 32
        if scenario.separation > 0:
            dpc += t * n * m * 8
        total = base + dpc + (dense if method == "qp" else 0)
    return MemoryEstimate(method, float(total), n, t, k)


def check_memory(
    scenario: Scenario,
    method: str,
    horizon: int,
    *,
    limit_gb: float | None = None,
    graph_nodes: int | None = None,
) -> MemoryEstimate:
    """Refuse a solve whose estimated memory exceeds ``limit_gb`` (default 4 GB).

    Parameters
    ----------
    scenario, method, horizon, graph_nodes
        As for :func:`estimate_memory`.
    limit_gb : float or None
        The cap in GB (10^9 bytes); ``None``: :data:`DEFAULT_MEMORY_LIMIT_GB`.

    Returns
    -------
    MemoryEstimate
        The estimate, when it is within the limit.

    Raises
    ------
    InputError
        Naming the estimate, the limit and the option that raises it (exit 2);
        also for a ``limit_gb`` that is not a finite number > 0.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(10, 10), agents=(Agent("a", (0, 0), (9, 9)),))
    >>> check_memory(s, "dpc", 12).cells
    100
    >>> check_memory(s, "dpc", 12, limit_gb=1e-6)
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: memory_limit: this solve needs about ... GB for dpc ...
    """
    limit = DEFAULT_MEMORY_LIMIT_GB if limit_gb is None else check_limit(limit_gb)
    est = estimate_memory(scenario, method, horizon, graph_nodes=graph_nodes)
    if est.gigabytes > limit:
        raise InputError(
            f"this solve needs {est.describe()}, more than the limit of {limit:g} GB;"
            f" raise the limit with --memory-limit GB (memory_limit= in dpcopt.solve),"
            " or use a smaller map, a shorter horizon or fewer agents",
            file=scenario.source,
            key="memory_limit",
        )
    return est


def check_limit(value: object) -> float:
    """A memory limit in GB: a finite number > 0."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise InputError("expected a finite number of GB > 0", key="memory_limit", value=value)
    return float(value)
