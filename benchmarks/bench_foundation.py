"""Loading a MovingAI scenario and building every pruned time-expanded graph.

The target: random-32-32-10 with 50 agents, default horizon, under 1 s.

    python benchmarks/bench_foundation.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from dpcopt.graph import _GRAPH_CACHE, default_horizon, time_expanded_graphs
from dpcopt.loading import scenario_from_mapping

SHARED = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai"


def once(count: int) -> tuple[float, float, int, int]:
    _GRAPH_CACHE.clear()  # measure a cold build, as a fresh `dpcopt solve` sees it
    t0 = time.perf_counter()
    s = scenario_from_mapping(
        {
            "map": {"file": str(SHARED / "maps" / "random-32-32-10.map")},
            "agents": {
                "scen": str(SHARED / "scens" / "random-32-32-10-random-1.scen"),
                "count": count,
            },
        }
    )
    t1 = time.perf_counter()
    tegs = time_expanded_graphs(s)
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, default_horizon(s), sum(t.num_nodes for t in tegs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--agents", type=int, default=50)
    args = ap.parse_args()
    if not SHARED.is_dir():
        raise SystemExit(f"benchmark data not found at {SHARED}")
    runs = [once(args.agents) for _ in range(args.repeat)]
    load = statistics.median(r[0] for r in runs)
    build = statistics.median(r[1] for r in runs)
    print(
        f"random-32-32-10, {args.agents} agents, default horizon {runs[0][2]}, {runs[0][3]} pruned nodes"
    )
    print(
        f"median load {load * 1e3:.1f} ms, build {build * 1e3:.1f} ms, total {(load + build) * 1e3:.1f} ms"
        f" (target < 1000 ms: {'met' if load + build < 1 else 'NOT met'}) over {args.repeat} runs"
    )


if __name__ == "__main__":
    main()
