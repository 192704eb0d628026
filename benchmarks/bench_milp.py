"""The exact MILP on the benchmark families: time to optimality, and DPC's gap.

    python benchmarks/bench_milp.py                       # every part (a few minutes)
    python benchmarks/bench_milp.py --part crossing --repeat 5
    python benchmarks/bench_milp.py --part mapf --time-limit 60

Parts:

- ``crossing``: examples/scenarios/crossing-8x8.yaml (a 2x2 formation crossing to
  its mirror image; pi = 3 for all pairs, r = 1, horizon 14). Target: optimal in <= 2 s.
- ``grid16``: a seeded 16x16 map with 10 % obstacles, the same formation (4 agents,
  pi = 3, r = 1, horizon 26), translated and mirrored. Target: optimal in <= 30 s.
  Also with ``joint=False`` (the milp's search before its joint searches).
- ``formation``: the crossing on empty n x n maps, n = 8, 10, 12, ... until the MILP
  no longer proves optimality within the time limit.
- ``mapf``: MovingAI random-32-32-10-random-1 under the MAPF conventions with
  10, 20, 30, ... agents, against the reference optima of shared/benchmarks/README.md.

Times are wall seconds of the method (the front door's ``solve_time``), medians over
``--repeat`` runs where repeated; the machine is shared, so expect noise.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import dpcopt
from dpcopt.graph import default_horizon
from dpcopt.loading import load_scenario, scenario_from_mapping
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

REPO = Path(__file__).resolve().parents[1]
MOVINGAI = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai"
MAPF_REFERENCE = {10: 232, 20: 474, 30: 720, 50: 1118}  # shared/benchmarks/README.md


def formation(grid: GridMap, mirror: bool) -> Scenario:
    """Four agents in a 2x2 formation (spacing 2) from the top-left to the bottom-right."""
    w, h = grid.width, grid.height
    starts = [(0, 0), (2, 0), (0, 2), (2, 2)]
    if mirror:
        goals = [(w - 1 - x, h - 1 - y) for x, y in starts]
    else:
        goals = [(x + w - 3, y + h - 3) for x, y in starts]
    pairs = tuple((k, l) for k in range(4) for l in range(k + 1, 4))
    return Scenario(
        grid=grid,
        agents=tuple(Agent(n, s, g) for n, s, g in zip("abcd", starts, goals)),
        moves=8,
        cost="distance",
        separation=1.0,
        communication=(CommunicationWindow(0, None, pairs, 3.0),),
        name=f"formation-{w}x{h}{'-mirror' if mirror else ''}",
    )


def random_grid(size: int, density: float, seed: int) -> GridMap:
    """A seeded map with ``density`` of its cells blocked, the formation corners kept free."""
    rng = np.random.default_rng(seed)
    free = np.ones((size, size), dtype=bool)
    free.flat[rng.choice(size * size, round(density * size * size), replace=False)] = False
    for x, y in [(0, 0), (2, 0), (0, 2), (2, 2)]:
        free[y, x] = free[size - 1 - y, size - 1 - x] = free[y + size - 3, x + size - 3] = True
    return GridMap(free, name=f"random-{size}-{seed}")


def measure(s: Scenario, repeat: int, **options) -> dict:
    cpu = time.process_time()
    runs = [dpcopt.solve(s, method="milp", **options) for _ in range(repeat)]
    cpu = (time.process_time() - cpu) / repeat
    r = runs[-1]
    return {
        "status": r.status,
        "cost": r.cost,
        "bound": r.lower_bound,
        "time": statistics.median(x.solve_time for x in runs),
        "times": [round(x.solve_time, 2) for x in runs],
        "models": len(r.extra.get("models", [])),
        "variables": r.extra.get("model", {}).get("variables"),
        "cpu": cpu,
    }


def dpc_gap(s: Scenario, optimum: float | None) -> str:
    try:
        d = dpcopt.solve(s, method="dpc")
    except ImportError:
        return "dpc unavailable"
    if not d.success or optimum is None:
        return f"dpc {d.status}"
    gap = (d.cost - optimum) / d.cost if d.cost else 0.0
    return f"dpc {d.cost:.4f} in {d.solve_time:.2f}s, gap {100 * gap:.2f}%"


def line(name: str, m: dict, extra: str = "") -> str:
    cost = "-" if m["cost"] is None else f"{m['cost']:.4f}"
    bound = "-" if m["bound"] is None else f"{m['bound']:.4f}"
    return (
        f"{name:34s} {m['status']:9s} cost {cost:>10s} bound {bound:>10s} "
        f"median {m['time']:7.2f}s {m['times']} cpu {m['cpu']:.2f}s  models {m['models']}  {extra}"
    )


def part_crossing(args) -> None:
    s = load_scenario(REPO / "examples" / "scenarios" / "crossing-8x8.yaml")
    cold = measure(s, args.repeat, time_limit=args.time_limit)
    print(
        line(
            "crossing-8x8 budget",
            cold,
            dpc_gap(s, cold["cost"] if cold["status"] == "optimal" else None),
        )
    )
    print(
        line(
            "crossing-8x8 budget + dpc start",
            measure(s, args.repeat, time_limit=args.time_limit, warm_start="dpc"),
        )
    )
    print(line("crossing-8x8 direct", measure(s, 1, time_limit=args.time_limit, strategy="direct")))


def part_grid16(args) -> None:
    grid = random_grid(16, 0.10, seed=args.seed)
    for mirror in (False, True):
        s = formation(grid, mirror).with_horizon(26)
        variants = (
            ("", {}),
            (" + dpc start", {"warm_start": "dpc"}),
            (" joint off", {"joint": False}),  # the search before the joint searches
        )
        for label, opts in variants:
            m = measure(s, 1, time_limit=args.time_limit, **opts)
            tail = dpc_gap(s, m["cost"] if m["status"] == "optimal" else None) if not opts else ""
            print(line(f"{s.name}{label}", m, tail))


def part_formation(args) -> None:
    for n in range(8, 33, 2):
        s = formation(GridMap.empty(n, n), mirror=True)
        m = measure(s, 1, time_limit=args.time_limit, warm_start="dpc")
        proved = m["cost"] if m["status"] == "optimal" else None
        print(line(f"{s.name} (horizon {default_horizon(s)})", m, dpc_gap(s, proved)))
        if m["status"] != "optimal":
            break


def part_mapf(args) -> None:
    if not MOVINGAI.is_dir():
        print(f"mapf: MovingAI data not found at {MOVINGAI}")
        return
    for count in range(10, 101, 10):
        s = scenario_from_mapping(
            {
                "map": {"file": str(MOVINGAI / "maps" / "random-32-32-10.map")},
                "agents": {
                    "scen": str(MOVINGAI / "scens" / "random-32-32-10-random-1.scen"),
                    "count": count,
                },
            }
        )
        m = measure(s, 1, time_limit=args.time_limit)
        ref = MAPF_REFERENCE.get(count)
        check = "" if ref is None else f"reference {ref} {'ok' if m['cost'] == ref else 'MISMATCH'}"
        proved = m["cost"] if m["status"] == "optimal" else None
        print(line(f"random-32-32-10 {count} agents", m, f"{check} {dpc_gap(s, proved)}"))
        if m["status"] != "optimal":
            break


PARTS = {
    "crossing": part_crossing,
    "grid16": part_grid16,
    "formation": part_formation,
    "mapf": part_mapf,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default=",".join(PARTS), help=f"comma-separated: {', '.join(PARTS)}")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    for name in args.part.split(","):
        PARTS[name.strip()](args)


if __name__ == "__main__":
    main()
