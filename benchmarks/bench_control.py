"""Benchmark: formation control of a large team (target: 100 agents, 350 s, 0.01 s, <= 10 s).

A leader and a square grid of followers on a 60 m circle; each follower uses
its grid neighbours' information (a spanning tree rooted at the leader),
the potential acts between all agents closer than R, two discs stand near
the path, and the followers start with random offsets and estimation
errors. Prints the median over ``--repeat`` runs of the wall time and of the
process CPU time (the CPU time is what to compare on a shared machine).

Usage::

    .venv/bin/python benchmarks/bench_control.py [--agents 100] [--duration 350]
        [--step 0.01] [--repeat 3] [--range 2.5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from dpcopt.control import (
    CircleReference,
    ControlConfig,
    Desired,
    Obstacles,
    RangeTopology,
    simulate,
)
from dpcopt.formation.topology import Topology


def grid_team(
    agents: int, *, duration: float, step: float, seed: int = 1, comm_range: float | None = None
) -> ControlConfig:
    """The benchmark problem: ``agents`` vehicles in a square-ish grid formation 2 m apart.

    ``comm_range``: a range-based topology instead of the fixed grid links.
    """
    side = math.ceil(math.sqrt(agents))
    cells = np.array([(i % side, i // side) for i in range(agents)], dtype=float) * 2.0
    offsets = cells - cells[0]
    names = tuple(f"a{i}" for i in range(agents))
    a = np.zeros((agents, agents))
    index = {tuple(c): i for i, c in enumerate(cells)}
    for k, c in enumerate(cells):
        for dx, dy in ((-2, 0), (2, 0), (0, -2), (0, 2)):
            j = index.get((c[0] + dx, c[1] + dy))
            if j is not None:
                a[k, j] = 1.0
    a[0] = 0.0  # the leader listens to no one
    circle = CircleReference(centre=(0.0, 0.0), radius=60.0, period=350.0)
    desired = Desired(circle, offsets)
    rng = np.random.default_rng(seed)
    start = desired.at(0.0)[0] + rng.uniform(-0.3, 0.3, (agents, 2))
    obstacles = Obstacles.build(2, circles=[((0.0, 0.0), 5.0), ((-75.0, 0.0), 3.0)])
    return ControlConfig(
        names=names,
        position=start,
        estimate=start + rng.normal(0.0, 0.05, (agents, 2)),
        desired=desired,
        topology=Topology(names, a) if comm_range is None else RangeTopology(comm_range, deaf=(0,)),
        gamma=2.0,
        R=1.5,
        r=0.8,
        obstacles=obstacles,
        duration=duration,
        step=step,
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", type=int, default=100)
    p.add_argument("--duration", type=float, default=350.0)
    p.add_argument("--step", type=float, default=0.01)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument(
        "--range",
        type=float,
        default=None,
        dest="comm_range",
        help="range-based topology with this range (m) instead of the grid links",
    )
    args = p.parse_args()
    cfg = grid_team(args.agents, duration=args.duration, step=args.step, comm_range=args.comm_range)
    walls, cpus = [], []
    for _ in range(args.repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        run = simulate(cfg)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    topo = "grid links" if args.comm_range is None else f"range {args.comm_range:g} m"
    print(
        f"agents={args.agents} topology={topo} simulated={args.duration:g}s step={args.step:g}s "
        f"steps={run.steps} evaluations={run.evaluations}"
    )
    print(
        f"wall median {wall:.2f} s (runs: {', '.join(f'{w:.2f}' for w in walls)}); "
        f"cpu median {cpu:.2f} s; {1e6 * cpu / run.evaluations:.1f} us cpu per evaluation"
    )
    print(f"target 10 s: wall/target = {wall / 10.0:.2f}, cpu/target = {cpu / 10.0:.2f}")
    print(
        f"min distance {run.min_distance_steps:.3f} m (r = {cfg.r:g}), breaches {run.breaches}, "
        f"neighbour rebuilds {run.rebuilds}, step halvings {run.retries}"
    )


if __name__ == "__main__":
    main()
