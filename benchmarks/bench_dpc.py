"""Benchmarks of the DPC planner; the numbers go to docs/dpc.md.

Sections (``--sections``, comma-separated; default all but ``ablation``):

- ``crossing``: the 8x8 four-agent crossing (examples/scenarios/crossing-8x8.yaml),
  median wall time of warm runs (target: a valid plan in < 0.1 s);
- ``mapf``: MovingAI random-32-32-10, scenarios random-1..5, 10/20/30/50 agents,
  MAPF conventions; success, median time (target <= 5 s at 50 agents), sum of
  costs against the reference optima (target within 2 %), and pymapf's CBS on
  the same instances in the same run (``--cbs-timeout`` seconds each);
- ``constrained``: 8 vehicles on random-32-32-10 under pi = 4 on a spanning tree
  and r = 1 (benchmarks/dpc-spanning-tree-8.yaml; target a valid plan in <= 10 s);
- ``orders``: sequential (Gauss-Seidel) against synchronous (Jacobi) updates;
- ``ablation``: weight scope x increment rule x step size, the evidence for the defaults;
- ``starts``: starting plan x who replans x avoid price.

Run: ``.venv/bin/python benchmarks/bench_dpc.py [--sections mapf] [--quick]``.
Every plan is checked by dpcopt's independent validator (through ``dpcopt.solve``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import dpcopt
from dpcopt.loading import load_scenario, scenario_from_mapping

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
MOVINGAI = REPO.parent / "shared" / "benchmarks" / "movingai"
sys.path.insert(0, str(HERE))
from mapf_peer import peer_available, solve_cbs  # noqa: E402

# shared/benchmarks/README.md: optimal sums of costs from a CBS-family solver.
REFERENCE = {
    ("random-32-32-10-random-1", 10): 232,
    ("random-32-32-10-random-1", 20): 474,
    ("random-32-32-10-random-1", 30): 720,
    ("random-32-32-10-random-1", 50): 1118,
}


def mapf_scenario(map_name: str, scen: str, count: int):
    return scenario_from_mapping(
        {
            "map": {"file": str(MOVINGAI / "maps" / f"{map_name}.map")},
            "agents": {"scen": str(MOVINGAI / "scens" / f"{scen}.scen"), "count": count},
        }
    )


def first_valid(result) -> dict | None:
    return next((h for h in result.extra.get("history", []) if h["violation"] == 0), None)


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")


def section_crossing(args, out):
    path = REPO / "examples" / "scenarios" / "crossing-8x8.yaml"
    s = load_scenario(path)
    dpcopt.solve(s, method="dpc")  # warm-up: imports, caches
    for update in ("sequential", "synchronous"):
        times, result = [], None
        for seed in range(args.repeats):
            start = time.perf_counter()
            result = dpcopt.solve(s, method="dpc", update=update, seed=seed)
            times.append(time.perf_counter() - start)
        fv = first_valid(result)
        print(
            f"crossing-8x8 {update:11s} status={result.status} cost={result.cost:.4f} "
            f"bound={result.lower_bound:.4f} median={median(times):.4f}s max={max(times):.4f}s "
            f"first-valid={fv['time']:.4f}s (iteration {fv['iteration']})"
        )
        out.append(
            {
                "section": "crossing",
                "update": update,
                "status": result.status,
                "cost": result.cost,
                "lower_bound": result.lower_bound,
                "median_time": median(times),
            }
        )


def section_mapf(args, out):
    counts = [10, 20] if args.quick else [10, 20, 30, 50]
    scens = [1, 2] if args.quick else [1, 2, 3, 4, 5]
    cbs = peer_available() and not args.no_cbs
    if not cbs:
        print("(pymapf not installed or --no-cbs: CBS column skipped; pip install pymapf)")
    print(
        f"{'agents':>6} {'scen':>4} | {'dpc':>8} {'time':>7} {'cost':>6} {'bound':>6} {'ref':>5} | "
        f"{'cbs':>8} {'time':>7} {'cost':>6}"
    )
    for n in counts:
        rows = []
        for i in scens:
            scen = f"random-32-32-10-random-{i}"
            s = mapf_scenario("random-32-32-10", scen, n)
            r = dpcopt.solve(s, method="dpc", time_limit=args.time_limit, **args.options)
            peer = (
                solve_cbs(s, time_limit=args.cbs_timeout)
                if cbs
                else {"status": "-", "time": None, "cost": None}
            )
            ref = REFERENCE.get((scen, n))
            row = {
                "section": "mapf",
                "agents": n,
                "scen": i,
                "status": r.status,
                "time": r.solve_time,
                "cost": r.cost,
                "lower_bound": r.lower_bound,
                "reference": ref,
                "cbs_status": peer["status"],
                "cbs_time": peer["time"],
                "cbs_cost": peer["cost"],
            }
            rows.append(row)
            out.append(row)
            print(
                f"{n:>6} {i:>4} | {r.status:>8} {r.solve_time:7.3f} {r.cost or float('nan'):6.0f} "
                f"{r.lower_bound or float('nan'):6.0f} {ref or '':>5} | {peer['status']:>8} "
                f"{peer['time'] if peer['time'] is not None else float('nan'):7.3f} "
                f"{peer['cost'] if peer['cost'] is not None else float('nan'):6.0f}",
                flush=True,
            )
        ok = [x for x in rows if x["status"] in ("feasible", "optimal")]
        vs_opt = [
            x["cost"] / (x["reference"] or x["cbs_cost"]) - 1
            for x in ok
            if x["reference"] or (x["cbs_status"] == "solved" and x["cbs_cost"])
        ]
        cbs_ok = [x for x in rows if x["cbs_status"] == "solved"]
        print(
            f"  {n} agents: dpc success {len(ok)}/{len(rows)}, median {median([x['time'] for x in rows]):.3f}s, "
            f"cost over optimum: mean {100 * statistics.mean(vs_opt) if vs_opt else float('nan'):.2f}% "
            f"max {100 * max(vs_opt) if vs_opt else float('nan'):.2f}% ({len(vs_opt)} known optima); "
            f"cbs success {len(cbs_ok)}/{len(rows)}, median {median([x['cbs_time'] for x in cbs_ok]):.3f}s "
            f"(solved only)",
            flush=True,
        )


def section_constrained(args, out):
    s = load_scenario(HERE / "dpc-spanning-tree-8.yaml")
    for update in ("sequential", "synchronous"):
        r = dpcopt.solve(s, method="dpc", update=update, time_limit=args.time_limit)
        fv = first_valid(r)
        print(
            f"spanning-tree-8 {update:11s} status={r.status} cost={r.cost:.3f} bound={r.lower_bound:.3f} "
            f"gap={100 * (r.gap or 0):.2f}% time={r.solve_time:.3f}s horizon={r.horizon} "
            f"first-valid={fv['time'] if fv else float('nan'):.3f}s (iteration {fv['iteration'] if fv else '-'})"
        )
        out.append(
            {
                "section": "constrained",
                "update": update,
                "status": r.status,
                "cost": r.cost,
                "lower_bound": r.lower_bound,
                "time": r.solve_time,
            }
        )


def _study_set(quick: bool):
    cases = [
        (f"examples/{p.stem}", load_scenario(p))
        for p in sorted((REPO / "examples" / "scenarios").glob("*.yaml"))
    ]
    cases += [
        (f"corridor/{p.stem}", load_scenario(p))
        for p in sorted((HERE / "dpc-corridors").glob("*.yaml"))
    ]
    cases.append(("spanning-tree-8", load_scenario(HERE / "dpc-spanning-tree-8.yaml")))
    mapf = [
        ("random-32-32-10", 30),
        ("empty-8-8", 16),
        ("maze-32-32-2", 20),
        ("room-32-32-4", 30),
        ("random-32-32-10", 100),
    ]
    for map_name, n in mapf[:2] if quick else mapf:
        for i in (1, 2) if quick else (1, 2, 3):
            cases.append(
                (f"{map_name}:{n}:{i}", mapf_scenario(map_name, f"{map_name}-random-{i}", n))
            )
    return cases


def _study(configs, args, out, section):
    """Run every configuration on the study set, then compare costs case by case."""
    cases = _study_set(args.quick)
    print(
        f"{len(cases)} scenarios: examples, corridors, spanning-tree-8, MovingAI (empty, random, maze, room)"
    )
    results = {}
    for label, cfg in configs:
        rows = []
        for name, s in cases:
            r = dpcopt.solve(s, method="dpc", time_limit=args.time_limit, **cfg)
            fv = first_valid(r)
            rows.append(
                {
                    "case": name,
                    "ok": r.success,
                    "time": r.solve_time,
                    "cost": r.cost,
                    "lower_bound": r.lower_bound,
                    "iterations_to_valid": fv["iteration"] if fv else None,
                    "time_to_valid": fv["time"] if fv else None,
                }
            )
        results[label] = rows
        out.append({"section": section, "config": label, "rows": rows})
        print(f"  ran {label}", flush=True)
    # The yardstick per case: the cheapest valid plan any configuration found.
    best = {
        name: min((rows[i]["cost"] for rows in results.values() if rows[i]["ok"]), default=None)
        for i, (name, _) in enumerate(cases)
    }
    print(
        f"{'configuration':32s} {'valid':>6} {'median s':>8} {'max s':>6} {'it.':>4} "
        f"{'excess %':>8} {'worst %':>7}"
    )
    for label, rows in results.items():
        ok = [x for x in rows if x["ok"]]
        excess = [100 * (x["cost"] / best[x["case"]] - 1) for x in ok if best[x["case"]]]
        print(
            f"{label:32s} {len(ok):>3}/{len(rows):<2} {median([x['time'] for x in rows]):8.3f} "
            f"{max(x['time'] for x in rows):6.2f} {median([x['iterations_to_valid'] for x in ok]):4.0f} "
            f"{statistics.mean(excess):8.2f} {max(excess):7.2f}"
            + (
                f"  no plan: {', '.join(x['case'] for x in rows if not x['ok'])}"
                if len(ok) < len(rows)
                else ""
            )
        )
    print(
        "(it. = median iterations to the first valid plan; excess = cost above the cheapest plan any "
        "configuration found for that case, mean and worst over the cases solved)"
    )


def section_orders(args, out):
    _study(
        [
            ("update=sequential", {"update": "sequential"}),
            ("update=synchronous", {"update": "synchronous"}),
            ("update=synchronous inertia=0", {"update": "synchronous", "inertia": 0.0}),
        ],
        args,
        out,
        "orders",
    )


def section_starts(args, out):
    """Starting plan x who replans x avoid price: the evidence for the scale defaults."""
    paper = {"start": "independent", "replan": "all"}
    configs = [
        ("paper: independent/all avoid=1e-3", {**paper, "avoid": 1e-3}),
        ("independent/all avoid=10", {**paper, "avoid": 10.0}),
        ("prioritized/conflicts avoid=1e-3", {"avoid": 1e-3}),
        ("prioritized/conflicts avoid=1", {"avoid": 1.0}),
        ("prioritized/conflicts avoid=10", {"avoid": 10.0}),
        ("prioritized/all avoid=10", {"replan": "all", "avoid": 10.0}),
    ]
    _study(configs, args, out, "starts")


def section_ablation(args, out):
    configs = [("defaults", {})]
    for scope in ("pair", "step"):
        configs.append((f"scope={scope}", {"scope": scope}))
    for rule in ("proportional", "multiplicative"):
        configs.append((f"increment={rule}", {"increment": rule}))
    for step in (0.1, 0.5, 1.0):
        configs.append((f"step={step}", {"step": step}))
    configs += [
        ("avoid=0", {"avoid": 0.0}),
        ("jitter=0", {"jitter": 0.0}),
        ("improve=False", {"improve": False}),
    ]
    _study(configs, args, out, "ablation")


SECTIONS = {
    "crossing": section_crossing,
    "mapf": section_mapf,
    "constrained": section_constrained,
    "orders": section_orders,
    "ablation": section_ablation,
    "starts": section_starts,
}


def _options(text: str) -> dict:
    """``key=value,...`` as DPC options (numbers parsed, the rest strings)."""
    out: dict = {}
    for item in filter(None, text.split(",")):
        key, _, value = item.partition("=")
        try:
            out[key] = int(value)
        except ValueError:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = {"true": True, "false": False}.get(value.lower(), value)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sections", default="crossing,mapf,constrained,orders")
    p.add_argument("--quick", action="store_true", help="fewer instances")
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--time-limit", type=float, default=30.0, help="DPC's limit per instance (s)")
    p.add_argument(
        "--cbs-timeout", type=float, default=30.0, help="pymapf CBS's limit per instance (s)"
    )
    p.add_argument("--no-cbs", action="store_true")
    p.add_argument("--json", metavar="FILE", help="also write every row as JSON")
    p.add_argument(
        "--options",
        type=_options,
        default={},
        help="DPC options for mapf, e.g. avoid=10,start=independent",
    )
    args = p.parse_args(argv)
    out: list[dict] = []
    for name in args.sections.split(","):
        print(f"\n== {name}")
        SECTIONS[name.strip()](args, out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
