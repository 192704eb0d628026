"""Lower bounds: strength, MAPF at 100 agents, and the exact MILP they speed up.

    python benchmarks/bench_bounds.py --part strength        # examples + generated scenarios
    python benchmarks/bench_bounds.py --part mapf --agents 100 --instances 1 2 3 4 5
    python benchmarks/bench_bounds.py --part mapf --agents 50 --instances 1 --lp
    python benchmarks/bench_bounds.py --part milp16 --seeds 0 1 2 3 4
    python benchmarks/bench_bounds.py --part timelimit       # 32x32, 8 agents, chain, 20 s

Parts:

- ``strength``: on the constrained examples and generated constrained scenarios
  (8x8 to 32x32, 3 to 8 agents, distance and time rules), the share of the gap
  between the independent bound and the MILP optimum that the best bound of
  :func:`dpcopt.certify.lower_bounds` closes (median over instances the MILP
  proves; target >= 0.5).
- ``mapf``: MovingAI random-32-32-10-random-N with the first A agents under the
  MAPF conventions: every bound of ``dpcopt bound`` (``--methods``), its time
  (target <= 60 s), then the column-generation bound alone with the arc LP's
  cliques (rounds, convergence: converged it *is* the LP bound), against the LP
  method when ``--lp`` is given (both values must agree), and the CBS-family
  reference (random-1, 100 agents: 2347). Wall and CPU seconds.
- ``milp16``: the 16x16, 4-agent formation of bench_milp.py (seeded maps, both
  directions): time to optimal (target <= 30 s), with the milp's joint searches
  on and off (``--joint``; off is the search before them), CPU seconds, and the
  median of the per-instance time ratios.
- ``timelimit``: milp and lp on a generated 32x32, 8-agent chain scenario with
  ``time_limit=20``: wall time (target: the limit plus a few seconds).

Times are wall seconds on a shared machine: expect noise.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import dpcopt
from dpcopt.loading import load_scenario
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

REPO = Path(__file__).resolve().parents[1]
MOVINGAI = REPO.parent / "shared" / "benchmarks" / "movingai"
CBS_REFERENCE = {(1, 100): 2347}  # best lower bound of a CBS-family solver after 60 s


def generated(size: int, agents: int, cost: str, seed: int, topology: str = "chain") -> Scenario:
    """A seeded constrained scenario: a column of agents crossing the map, linked and separated."""
    rng = np.random.default_rng(seed)
    free = rng.random((size, size)) >= 0.1
    gap = max(1, (size - 2) // agents)
    starts = [(0, min(size - 1, 1 + gap * i)) for i in range(agents)]
    # odd seeds cross the column over (mirror image): the agents must pass each other
    goals = [(size - 1, size - 1 - y if seed % 2 else y) for _, y in starts]
    for x, y in starts + goals:
        free[y, x] = True
    if topology == "chain":
        pairs = tuple((i, i + 1) for i in range(agents - 1))
    else:
        pairs = tuple((0, i) for i in range(1, agents))
    return Scenario(
        grid=GridMap(free),
        agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(zip(starts, goals))),
        moves=8,
        cost=cost,
        separation=1.0,
        communication=(CommunicationWindow(0, None, pairs, float(gap + 1)),),
        name=f"gen-{size}-{agents}-{cost}-{seed}",
    )


def part_strength(args) -> None:
    from dpcopt.certify import lower_bounds

    cases = [load_scenario(p) for p in sorted((REPO / "examples" / "scenarios").glob("*.yaml"))]
    for size, k in args.sizes:
        for cost in ("distance", "time"):
            for seed in args.seeds:
                cases.append(generated(size, k, cost, seed))
    closed = []
    for s in cases:
        rep = lower_bounds(s, time_limit=args.time_limit)
        milp = dpcopt.solve(s, method="milp", time_limit=args.milp_limit)
        indep = rep.bounds.get("independent")
        note = ""
        if milp.status == "optimal" and indep is not None and rep.lower_bound is not None:
            if milp.cost > indep + 1e-6:
                share = (rep.lower_bound - indep) / (milp.cost - indep)
                closed.append(share)
                note = f"closes {100 * share:.0f}% of the gap"
            else:
                note = "independent bound is optimal"
        print(
            f"{s.name or '?':32s} indep {indep}  best {rep.lower_bound} ({rep.bound_source}, "
            f"{rep.solve_time:.2f}s)  milp {milp.status} {milp.cost} [{milp.solve_time:.1f}s]  {note}",
            flush=True,
        )
    if closed:
        print(f"median share of the gap closed: {statistics.median(closed):.2f} over {len(closed)}")


def _mapf(instance: int, agents: int) -> Scenario:
    from dpcopt.loading import scenario_from_mapping

    scen = MOVINGAI / "scens" / f"random-32-32-10-random-{instance}.scen"
    return scenario_from_mapping(
        {
            "map": {"file": str(MOVINGAI / "maps" / "random-32-32-10.map")},
            "agents": {"scen": str(scen), "count": agents},
        }
    )


def part_mapf(args) -> None:
    from dpcopt.bounds import colgen_bound
    from dpcopt.certify import DEFAULT_METHODS, lower_bounds
    from dpcopt.deadline import Deadline
    from dpcopt.graph import default_horizon, time_expanded_graphs
    from formulations.conflicts import cell_clique_rows, move_clique_rows

    methods = tuple(args.methods) if args.methods else DEFAULT_METHODS
    for i in args.instances:
        s = _mapf(i, args.agents)
        t, c = time.perf_counter(), time.process_time()
        rep = lower_bounds(s, methods=methods, time_limit=55.0)  # + loading: within 60 s
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        ref = CBS_REFERENCE.get((i, args.agents))
        extra = f"  CBS reference {ref}" if ref else ""
        print(
            f"random-{i} {args.agents} agents: best {rep.lower_bound} ({rep.bound_source}), "
            f"bounds {rep.bounds}, wall {wall:.1f}s cpu {cpu:.1f}s{extra}",
            flush=True,
        )
        # colgen alone, with the arc LP's cliques: converged, its value is the LP bound
        t, c = time.perf_counter(), time.process_time()
        graphs = time_expanded_graphs(s, default_horizon(s))
        g = graphs[0].graph
        cliques = (
            cell_clique_rows(g, s.separation),
            move_clique_rows(g, s.separation, s.separation_check),
        )
        cg = colgen_bound(s, graphs, deadline=Deadline(55.0), cliques=cliques)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        indep = rep.bounds.get("independent")
        print(
            f"  colgen: bound {cg.bound} (LP value {cg.value:.3f}, converged {cg.converged}) "
            f"in {cg.iterations} rounds, {cg.columns} paths, {cg.rows} rows, {cg.dp_calls} DPs; "
            f"wall {wall:.1f}s cpu {cpu:.1f}s; independent {indep}, WDG {rep.bounds.get('pairs')}"
            + (f", {ref - cg.bound:+.0f} to the CBS bound {ref}" if ref else ""),
            flush=True,
        )
        if args.lp:
            lp = dpcopt.solve(s, method="lp", engine="arcs", time_limit=args.lp_limit)
            value = lp.extra.get("lp_value")
            agree = "" if value is None else f", colgen - lp = {cg.value - value:+.2e}"
            print(
                f"  lp: {lp.status} bound {lp.lower_bound} ({lp.bound_source}, value {value}) "
                f"in {lp.solve_time:.1f}s{agree}",
                flush=True,
            )


def part_milp16(args) -> None:
    """Each seeded 16x16 formation with the joint searches off (the search before them) and on."""
    sys.path.insert(0, str(REPO / "benchmarks"))
    from bench_milp import formation, random_grid

    every = {"off": {"joint": False}, "on": {}}
    variants = every if args.joint == "both" else {args.joint: every[args.joint]}
    times: dict[str, list[float]] = {v: [] for v in variants}
    ratios = []
    for seed in args.seeds:
        for mirror in (False, True):
            s = formation(random_grid(16, 0.10, seed=seed), mirror)
            row = {}
            for name, opts in variants.items():
                cpu = time.process_time()
                r = dpcopt.solve(s, method="milp", time_limit=args.milp_limit, **opts)
                cpu = time.process_time() - cpu
                times[name].append(r.solve_time)
                row[name] = r.solve_time
                cost = "-" if r.cost is None else f"{r.cost:.4f}"
                print(
                    f"16x16 seed {seed} mirror {mirror} joint {name}: {r.status} {cost} "
                    f"bound {r.lower_bound:.4f} in {r.solve_time:.2f}s (cpu {cpu:.2f}s)",
                    flush=True,
                )
            if len(row) == 2:
                ratios.append(row["on"] / row["off"])
    for name, values in times.items():
        print(f"joint {name}: median {statistics.median(values):.2f}s over {len(values)}")
    if ratios:
        print(f"median ratio on/off {statistics.median(ratios):.3f} (per instance)")


def part_timelimit(args) -> None:
    s = generated(32, 8, "distance", 0)
    for method in ("milp", "lp"):
        t = time.perf_counter()
        r = dpcopt.solve(s, method=method, time_limit=20.0)
        print(
            f"{method}: {r.status} cost {r.cost} bound {r.lower_bound} wall {time.perf_counter() - t:.1f}s"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--part", choices=("strength", "mapf", "milp16", "timelimit"), required=True)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    p.add_argument("--instances", type=int, nargs="+", default=[1])
    p.add_argument("--agents", type=int, default=100)
    p.add_argument("--time-limit", type=float, default=30.0, help="seconds for the bounds")
    p.add_argument("--milp-limit", type=float, default=60.0)
    p.add_argument(
        "--sizes", type=lambda t: tuple(int(x) for x in t.split("x")), nargs="+",
        default=[(8, 3), (12, 4), (16, 4), (24, 6), (32, 8)],
        help="generated scenarios as SIZExAGENTS (default: 8x3 12x4 16x4 24x6 32x8)",
    )  # fmt: skip
    p.add_argument(
        "--joint", choices=("both", "on", "off"), default="both",
        help="milp16: the milp with its joint searches on, off (the search before them), or both",
    )  # fmt: skip
    p.add_argument("--lp", action="store_true")
    p.add_argument(
        "--methods", nargs="+", help="mapf: the bounds of dpcopt bound (default: its own)"
    )
    p.add_argument("--lp-limit", type=float, default=300.0)
    args = p.parse_args()
    {
        "strength": part_strength,
        "mapf": part_mapf,
        "milp16": part_milp16,
        "timelimit": part_timelimit,
    }[args.part](args)


if __name__ == "__main__":
    main()
