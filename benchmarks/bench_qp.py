"""The continuous formulation: refinement (length reduction, time) and the energy bound.

The benchmark: refined trajectories versus the grid plans they start
from, on the example scenarios and on 8 agents of random-32-32-10 (the
MovingAI scens ``random-1..N``, MAPF conventions). Grid plans come from
``--start`` (default ``dpc``). Times are medians over ``--repeat`` runs of
the refinement alone (``refine_trajectory``: boxes, OSQP set-up once, SCP).

    python benchmarks/bench_qp.py [--repeat 5] [--scens 5] [--start dpc]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from dpcopt.continuous import trajectory_length, validate_trajectory
from dpcopt.loading import load_scenario, scenario_from_mapping
from dpcopt.solve import solve
from formulations.qp import plan_energy
from formulations.qp_bound import displacement_bound, energy_bound
from formulations.qp_refine import refine_trajectory

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples" / "scenarios"
MOVINGAI = REPO.parent / "shared" / "benchmarks" / "movingai"


def movingai(scen: int, count: int):
    return scenario_from_mapping(
        {
            "name": f"random-32-32-10-random-{scen} x{count}",
            "map": {"file": str(MOVINGAI / "maps" / "random-32-32-10.map")},
            "agents": {
                "scen": str(MOVINGAI / "scens" / f"random-32-32-10-random-{scen}.scen"),
                "count": count,
            },
        }
    )


def run(name: str, scenario, start: str, repeat: int) -> dict | None:
    plan = solve(scenario, method=start, time_limit=60)
    if not plan.success:
        print(f"{name:<40} {start} gave {plan.status}: skipped")
        return None
    grid = plan.path_array()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        ref = refine_trajectory(scenario, grid)
        times.append(time.perf_counter() - t0)
    assert validate_trajectory(scenario, ref.trajectory, horizon=plan.horizon).valid
    t0 = time.perf_counter()
    bound = energy_bound(scenario, horizon=plan.horizon)
    bound_time = time.perf_counter() - t0
    row = {
        "name": name,
        "agents": scenario.num_agents,
        "horizon": plan.horizon,
        "grid": trajectory_length(grid),
        "refined": trajectory_length(ref.trajectory),
        "time": statistics.median(times),
        "iters": ref.iterations,
        "converged": ref.converged,
        "energy": plan_energy(scenario, grid),
        "bound": bound.bound if bound.status == "bound" else float("nan"),
        "l1": displacement_bound(scenario),
        "bound_time": bound_time,
    }
    row["reduction"] = 1 - row["refined"] / row["grid"] if row["grid"] else 0.0
    print(
        f"{name:<40} K={row['agents']:<2} T={row['horizon']:<3} grid {row['grid']:8.2f} "
        f"refined {row['refined']:8.2f} (-{100 * row['reduction']:4.1f} %) "
        f"{1e3 * row['time']:7.1f} ms, {row['iters']:2d} it{'' if ref.converged else ' (limit)'} | "
        f"E {row['energy']:6.1f} >= QP {row['bound']:6.1f}, L1 {row['l1']:6.1f} "
        f"({1e3 * bound_time:.1f} ms)"
    )
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--scens", type=int, default=5, help="MovingAI scens random-1..N")
    ap.add_argument("--agents", type=int, default=8)
    ap.add_argument("--start", default="dpc")
    args = ap.parse_args()
    groups: dict[str, list[dict]] = {"examples": [], "movingai": []}
    for path in sorted(EXAMPLES.glob("*.yaml")):
        row = run(path.stem, load_scenario(path), args.start, args.repeat)
        if row:
            groups["examples"].append(row)
    if MOVINGAI.is_dir():
        for i in range(1, args.scens + 1):
            row = run(
                f"random-32-32-10-random-{i}", movingai(i, args.agents), args.start, args.repeat
            )
            if row:
                groups["movingai"].append(row)
    else:
        print(f"MovingAI data not found at {MOVINGAI}: 32x32 rows skipped")
    for group, rows in groups.items():
        if not rows:
            continue
        red = statistics.median(r["reduction"] for r in rows)
        t = statistics.median(r["time"] for r in rows)
        ratio = statistics.median(r["bound"] / r["energy"] for r in rows if r["energy"])
        print(
            f"{group}: median length reduction {100 * red:.1f} %, median refinement "
            f"{1e3 * t:.1f} ms, median QP bound / grid energy {ratio:.2f} ({len(rows)} cases)"
        )


if __name__ == "__main__":
    main()
