"""Fixed-step RK4 over the whole team at once, with a barrier guard.

Each step evaluates the right-hand side four times; the last evaluation of
a step (at its end state) is the first of the next, so a run of ``N`` steps
costs ``4 N + 1`` evaluations. The avoidance potential is stiff near its
barrier ``||x|| = r``: when any stage of a step lands inside a barrier, the
step is redone as two half steps (recursively, up to ``MAX_HALVINGS``
times), so a fixed step never jumps an agent through another one. The
topology is held at its value at the start of each step.

Examples
--------
>>> import numpy as np
>>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
>>> from dpcopt.formation.topology import Topology
>>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
>>> cfg = ControlConfig(names=("a",), position=[[2.0, 0.0]], desired=Desired(ref, [[0, 0]]),
...     topology=Topology.complete(("a",)), duration=20.0, step=0.05)
>>> run = simulate(cfg)
>>> float(run.t[-1]), bool(np.abs(run.position[-1]).max() < 1e-3)
(20.0, True)
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from dpcopt.control.closed_loop import ClosedLoop
from dpcopt.control.config import ControlConfig
from dpcopt.control.dynamics import pack
from dpcopt.control.result import SimulationResult

__all__ = ["simulate", "MAX_HALVINGS"]

MAX_HALVINGS = 12


class _Monitor:
    """Separation and obstacle events at every step (true positions)."""

    def __init__(self, loop: ClosedLoop, r: float, obstacle_r: float) -> None:
        self.loop, self.r2, self.o_r = loop, r * r, obstacle_r
        self.min_s = np.inf
        self.min_clear = np.inf
        self.pairs: set[tuple[int, int]] = set()
        self.near: set[tuple[int, int]] = set()
        self.inside: set[tuple[int, int]] = set()
        self.breaches = self.obstacle_breaches = self.entries = 0
        self.breach_time = self.obstacle_breach_time = 0.0

    def __call__(self, eta: np.ndarray, h: float) -> None:
        loop = self.loop
        s = loop.pair_distances2(eta)
        if len(s):
            low = float(s.min())
            self.min_s = min(self.min_s, low)
            if low < self.r2 or self.pairs:
                hit = s < self.r2
                now = set(zip(loop.lists.i[hit].tolist(), loop.lists.j[hit].tolist()))
                self.breaches += len(now - self.pairs)
                self.breach_time += h if now else 0.0
                self.pairs = now
        else:
            self.pairs = set()
        if loop.lists.has_round or loop.lists.has_boxes:
            agents, index, clear = loop.obstacle_clearance(eta)
            low = float(clear.min())
            self.min_clear = min(self.min_clear, low)
            if low < self.o_r or self.near:
                hit = clear < self.o_r
                now = set(zip(agents[hit].tolist(), index[hit].tolist()))
                self.obstacle_breaches += len(now - self.near)
                self.obstacle_breach_time += h if now else 0.0
                self.near = now
                hit = clear < 0
                now = set(zip(agents[hit].tolist(), index[hit].tolist()))
                self.entries += len(now - self.inside)
                self.inside = now
        else:
            self.near, self.inside = set(), set()


def simulate(
    config: ControlConfig, *, progress: Callable[[int], None] | None = None
) -> SimulationResult:
    """Integrate the closed loop of ``config`` from 0 to ``config.duration``.

    Parameters
    ----------
    config : ControlConfig
        The problem: team, initial state, desired trajectories, gains, step
        and duration.
    progress : callable, optional
        Called with the number of steps done since the previous call (about
        200 times per run), e.g. ``tqdm.update``.

    Returns
    -------
    SimulationResult
        The trajectories at the recorded steps (every ``record_every``-th,
        the tracking times and the last), the separation and obstacle
        monitors of every step, and integration statistics.

    Examples
    --------
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> cfg = ControlConfig(names=("a",), position=[[1.0, 0.0]], desired=Desired(ref, [[0, 0]]),
    ...     topology=Topology.complete(("a",)), duration=1.0, step=0.1, record_every=5)
    >>> done = []
    >>> run = simulate(cfg, progress=done.append)
    >>> run.t.tolist(), run.evaluations, sum(done)
    ([0.0, 0.5, 1.0], 41, 10)
    """
    loop = ClosedLoop(config)
    h, n = config.step, config.num_steps
    record = np.zeros(n + 1, dtype=bool)
    record[:: config.record_every] = True
    record[-1] = True
    for tt in config.tracking_times:
        record[min(n, int(round(tt / h)))] = True
    rec = np.flatnonzero(record)
    k, d = config.num_agents, config.dimension
    out = {
        name: np.empty((len(rec), k, d))
        for name in ("position", "velocity", "estimate", "control", "desired", "desired_velocity")
    }
    stats = {"retries": 0, "failures": 0}

    def step(state: np.ndarray, t: float, dt: float, k1: np.ndarray, depth: int):
        k2, ok2 = loop.rate(t + 0.5 * dt, state + (0.5 * dt) * k1)
        k3, ok3 = loop.rate(t + 0.5 * dt, state + (0.5 * dt) * k2)
        k4, ok4 = loop.rate(t + dt, state + dt * k3)
        k2 += k3
        k2 *= 2.0
        k2 += k1
        k2 += k4
        new = state + (dt / 6.0) * k2
        loop.ensure_lists(new, k1, dt)
        k1n, ok1 = loop.rate(t + dt, new)
        if not (ok1 and ok2 and ok3 and ok4):
            if depth < MAX_HALVINGS:
                stats["retries"] += 1
                mid, k1m = step(state, t, 0.5 * dt, k1, depth + 1)
                return step(mid, t + 0.5 * dt, 0.5 * dt, k1m, depth + 1)
            stats["failures"] += 1
        return new, k1n

    state = pack(config.position, config.velocity, config.estimate)
    loop.begin_step(0.0, state)
    loop.lists.rebuild(state[0], state[1])
    k1, _ = loop.rate(0.0, state)
    monitor = _Monitor(loop, config.r, config.obstacle_r)
    chunk = max(1, n // 200)
    j = 0
    start = time.perf_counter()
    for i in range(n + 1):
        t = i * h
        if record[i]:
            pos_d, vel_d, _ = config.desired.at(t)
            out["position"][j], out["estimate"][j], out["velocity"][j] = state
            out["control"][j] = k1[2]
            out["desired"][j], out["desired_velocity"][j] = pos_d, vel_d
            j += 1
        monitor(state[0], h if i < n else 0.0)
        if i == n:
            break
        state, k1 = step(state, t, h, k1, 0)
        if loop.begin_step((i + 1) * h, state):
            k1, _ = loop.rate((i + 1) * h, state)
        if progress is not None and (i + 1) % chunk == 0:
            progress(chunk)
    if progress is not None and n % chunk:
        progress(n % chunk)
    wall = time.perf_counter() - start
    return SimulationResult(
        names=config.names,
        t=rec * h,
        config=config,
        min_distance_steps=float(np.sqrt(monitor.min_s)),
        breaches=monitor.breaches,
        breach_time=monitor.breach_time,
        min_obstacle_clearance_steps=float(monitor.min_clear),
        obstacle_breaches=monitor.obstacle_breaches,
        obstacle_entries=monitor.entries,
        obstacle_breach_time=monitor.obstacle_breach_time,
        steps=n,
        evaluations=loop.evaluations,
        retries=stats["retries"],
        guard_failures=stats["failures"],
        rebuilds=loop.lists.rebuilds,
        switches=loop.links.switches,
        wall_time=wall,
        **out,
    )
