"""DPC at scale: hundreds of agents on MovingAI maps, and large formations.

Every case runs in a fresh child process, so that its peak resident memory
(``ru_maxrss``) is its own; each plan is checked by dpcopt's independent
validator (through ``dpcopt.solve``). Times are wall seconds inside the method
and, next to them, CPU seconds of the process (``time.process_time``): on a
loaded machine the wall time overstates the work.

Sections (``--sections``, comma-separated; default all):

- ``mapf200``: random-32-32-10, random-1..5, 200 agents, 10 s limit, seeds
  (``--seeds``): time to the first valid plan and the cost at 10 s, against
  LaCAM3's 10-s plan on random-1 (4906, shared/benchmarks/README.md);
- ``maps``: den312d-random-1 (100 agents), warehouse-10-20-10-2-1-random-1
  (100), random-64-64-10-random-1 (200), room-32-32-4-random-1/2 (50), 10 s;
- ``beyond``: random-64-64-10 and warehouse with growing agent counts
  (``--counts``), 30 s (``--beyond-limit``): the largest count with a valid plan, and how the time
  to the first valid plan (wall and CPU) and the peak RSS grow with the agents
  (``rss`` is the child's peak, ``base`` its peak before the solve: Python,
  numpy and the scenario); this is the issue's memory benchmark (peak RSS at
  200 and 400 agents);
- ``formation``: 32 and 64 vehicles in a block formation (spacing 2) crossing a
  64x64 map with 10 % random obstacles (open start and goal areas), communication ``pi = 4`` on a comb
  spanning tree (rows chained, the first column chained: leader v0), separation
  1 along the motion, 8 moves, distance cost; 30 s and 60 s limits.

Run: ``.venv/bin/python benchmarks/bench_dpc_scale.py [--sections mapf200] [--options k=v,...]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
MOVINGAI = REPO.parent / "shared" / "benchmarks" / "movingai"
LACAM3_10S = {("random-32-32-10-random-1", 200): 4906}


def mapf_case(map_name: str, scen: str, count: int) -> dict:
    return {
        "map": {"file": str(MOVINGAI / "maps" / f"{map_name}.map")},
        "agents": {"scen": str(MOVINGAI / "scens" / f"{scen}.scen"), "count": count},
    }


def formation_case(count: int, *, seed: int = 0, size: int = 64, spacing: int = 2) -> dict:
    """A ``cols x rows`` block of ``count`` vehicles from the top-left to the bottom-right."""
    import numpy as np

    cols = 8
    rows = count // cols
    rng = np.random.default_rng(seed)
    free = rng.random((size, size)) >= 0.10
    x0, y0 = 1, 1
    gx0 = size - 2 - spacing * (cols - 1)
    gy0 = size - 2 - spacing * (rows - 1)
    # The formation's start and goal areas are open (docks); the rest has 10 % obstacles.
    w, h = spacing * (cols - 1), spacing * (rows - 1)
    free[max(0, y0 - 1) : y0 + h + 2, max(0, x0 - 1) : x0 + w + 2] = True
    free[gy0 - 1 : gy0 + h + 2, gx0 - 1 : gx0 + w + 2] = True
    agents, names = [], []
    for r in range(rows):
        for c in range(cols):
            start = (x0 + spacing * c, y0 + spacing * r)
            goal = (gx0 + spacing * c, gy0 + spacing * r)
            free[start[1], start[0]] = free[goal[1], goal[0]] = True
            name = f"v{r * cols + c}"
            names.append(name)
            agents.append({"name": name, "start": list(start), "goal": list(goal)})
    pairs = [
        [names[r * cols + c], names[r * cols + c + 1]] for r in range(rows) for c in range(cols - 1)
    ]
    pairs += [[names[r * cols], names[(r + 1) * cols]] for r in range(rows - 1)]
    grid = ["".join("." if free[y, x] else "@" for x in range(size)) for y in range(size)]
    return {
        "name": f"formation-{count}",
        "map": {"rows": grid},
        "moves": 8,
        "cost": "distance",
        "agents": agents,
        "constraints": {
            "separation": 1.0,
            "separation_check": "motion",
            "communication": {"distance": 4.0, "pairs": pairs},
        },
    }


def run_one(spec: dict) -> dict:
    """Solve one case in this process and report (the child side)."""
    import dpcopt
    from dpcopt.loading import scenario_from_mapping

    s = scenario_from_mapping(spec["scenario"])
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    wall, cpu = time.perf_counter(), time.process_time()
    r = dpcopt.solve(s, method="dpc", time_limit=spec["time_limit"], **spec["options"])
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    h = r.extra.get("history", [])
    first = next((x for x in h if x["valid"]), None)
    return {
        "status": r.status,
        "valid": r.success,
        "cost": r.cost,
        "lower_bound": r.lower_bound,
        "method_time": r.solve_time,
        "wall": wall,
        "cpu": cpu,
        "first_valid_time": first["time"] if first else None,
        "first_valid_cpu": first["cpu_time"] if first else None,
        "first_valid_cost": first["cost"] if first else None,
        "horizon": r.horizon,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "base_rss_mb": base,
        "curve": [(x["time"], x["best_cost"]) for x in h if x["best_cost"] is not None],
    }


def run(label: str, scenario: dict, time_limit: float, options: dict, seed: int = 0) -> dict:
    spec = {"scenario": scenario, "time_limit": time_limit, "options": {**options, "seed": seed}}
    proc = subprocess.run(
        [sys.executable, __file__, "--one", json.dumps(spec)],
        capture_output=True,
        text=True,
        timeout=time_limit * 4 + 120,
    )
    if proc.returncode != 0:
        row = {"status": "error", "valid": False, "error": proc.stderr.strip().splitlines()[-1:]}
    else:
        row = json.loads(proc.stdout.strip().splitlines()[-1])
    row.update(label=label, seed=seed, time_limit=time_limit)
    print(_line(row), flush=True)
    return row


def _fmt(x, spec=".2f"):
    return "-" if x is None else format(x, spec)


def _line(r: dict) -> str:
    return (
        f"{r['label']:36s} seed {r['seed']} {r['status']:>8} cost {_fmt(r.get('cost'), '.1f'):>8} "
        f"bound {_fmt(r.get('lower_bound'), '.1f'):>8} first valid {_fmt(r.get('first_valid_time'))} s "
        f"(cpu {_fmt(r.get('first_valid_cpu'))}) total {_fmt(r.get('method_time'))} s "
        f"(cpu {_fmt(r.get('cpu'))}) rss {_fmt(r.get('peak_rss_mb'), '.0f')} MB"
        f" (base {_fmt(r.get('base_rss_mb'), '.0f')})"
    )


def _median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def _summary(label: str, rows: list[dict]) -> None:
    ok = [r for r in rows if r["valid"]]
    print(
        f"  {label}: valid {len(ok)}/{len(rows)}, median first valid "
        f"{_fmt(_median([r['first_valid_time'] for r in rows]))} s (cpu "
        f"{_fmt(_median([r['first_valid_cpu'] for r in rows]))}), median cost "
        f"{_fmt(_median([r['cost'] for r in ok]), '.1f')}",
        flush=True,
    )


def section_mapf200(args, out):
    for i in range(1, 6):
        scen = f"random-32-32-10-random-{i}"
        rows = [
            run(f"{scen}:200", mapf_case("random-32-32-10", scen, 200), 10.0, args.options, seed)
            for seed in range(args.seeds)
        ]
        out += rows
        ref = LACAM3_10S.get((scen, 200))
        _summary(f"{scen} 200 agents" + (f" (LaCAM3 10 s: {ref})" if ref else ""), rows)


def section_maps(args, out):
    cases = [
        ("den312d", "den312d-random-1", 100),
        ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-random-1", 100),
        ("random-64-64-10", "random-64-64-10-random-1", 200),
        ("room-32-32-4", "room-32-32-4-random-1", 50),
        ("room-32-32-4", "room-32-32-4-random-2", 50),
    ]
    for map_name, scen, n in cases:
        if not (MOVINGAI / "maps" / f"{map_name}.map").is_file():
            print(f"  {map_name}: map not in shared/benchmarks/movingai/maps, skipped")
            continue
        rows = [
            run(f"{scen}:{n}", mapf_case(map_name, scen, n), args.time_limit, args.options, seed)
            for seed in range(args.seeds)
        ]
        out += rows
        _summary(f"{scen} {n} agents", rows)


def section_beyond(args, out):
    for map_name in ("random-64-64-10", "warehouse-10-20-10-2-1"):
        scen = f"{map_name}-random-1"
        rows = []
        for n in args.counts:
            row = run(f"{scen}:{n}", mapf_case(map_name, scen, n), args.beyond_limit, args.options)
            row["agents"] = n
            rows.append(row)
            if not row["valid"]:
                print(
                    f"  {map_name}: no valid plan in {args.beyond_limit:g} s at {n} agents;"
                    " stopping here"
                )
                break
        out += rows
        _growth(map_name, rows, args.beyond_limit)


def _growth(label: str, rows: list[dict], limit: float) -> None:
    """How the first valid plan's time and the peak memory grow with the agents (valid rows)."""
    ok = [r for r in rows if r["valid"]]
    largest = max((r["agents"] for r in ok), default=None)
    print(f"  {label}: largest count with a valid plan in {limit:g} s: {largest}")
    print("    agents  first valid s (cpu)   peak RSS MB (above base)   cost")
    for r in ok:
        print(
            f"    {r['agents']:6d}  {_fmt(r['first_valid_time']):>6} ({_fmt(r['first_valid_cpu'])})"
            f"   {_fmt(r['peak_rss_mb'], '.0f'):>6} ({_fmt(r['peak_rss_mb'] - r['base_rss_mb'], '.0f')})"
            f"   {_fmt(r['cost'], '.0f')}"
        )
    if len(ok) >= 2:
        a, b = ok[0], ok[-1]
        ratio = b["agents"] / a["agents"]
        cpu = (b["first_valid_cpu"] or 0) / max(a["first_valid_cpu"] or 1e-9, 1e-9)
        mem = (b["peak_rss_mb"] - b["base_rss_mb"]) / max(a["peak_rss_mb"] - a["base_rss_mb"], 1e-9)
        print(
            f"    {a['agents']} -> {b['agents']} agents (x{ratio:.1f}): first-valid CPU x{cpu:.1f},"
            f" RSS above base x{mem:.1f}"
        )


def section_formation(args, out):
    for n, limit in ((32, 30.0), (64, 60.0)):
        rows = [
            run(f"formation-{n} (pi=4, r=1 motion)", formation_case(n), limit, args.options, seed)
            for seed in range(args.seeds)
        ]
        out += rows
        _summary(f"formation {n} ({limit:g} s)", rows)
        # The horizon that kept the block together (dpcopt.dpc.formation: the pace is the horizon's).
        print(f"  horizons of the plans: {[r.get('horizon') for r in rows]}", flush=True)


SECTIONS = {
    "mapf200": section_mapf200,
    "maps": section_maps,
    "beyond": section_beyond,
    "formation": section_formation,
}


def _options(text: str) -> dict:
    out: dict = {}
    for item in filter(None, text.split(",")):
        key, _, value = item.partition("=")
        for cast in (int, float):
            try:
                out[key] = cast(value)
                break
            except ValueError:
                continue
        else:
            out[key] = {"true": True, "false": False}.get(value.lower(), value)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--one", help=argparse.SUPPRESS)
    p.add_argument("--sections", default="mapf200,maps,beyond,formation")
    p.add_argument("--seeds", type=int, default=3, help="seeds per case (median reported)")
    p.add_argument("--time-limit", type=float, default=10.0, help="limit of the maps section (s)")
    p.add_argument(
        "--counts", type=lambda t: [int(x) for x in t.split(",")], default=[200, 400, 600, 800]
    )
    p.add_argument(
        "--beyond-limit", type=float, default=30.0, help="limit of the beyond section (s)"
    )
    p.add_argument(
        "--options", type=_options, default={}, help="DPC options, e.g. start=prioritized"
    )
    p.add_argument("--json", metavar="FILE", help="also write every row as JSON")
    args = p.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(json.loads(args.one))))
        return 0
    out: list[dict] = []
    for name in args.sections.split(","):
        print(f"\n== {name}", flush=True)
        SECTIONS[name.strip()](args, out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
