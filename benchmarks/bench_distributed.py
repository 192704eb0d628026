"""Distributed DPC: convergence against message loss and delay; the numbers go to docs/dpc.md.

For every case, centralised DPC (the default method) runs once, then the
protocol (``execution="distributed"``, simulated backend) runs at

- ``loss`` in 0, 0.1, 0.3, 0.5 with ``delay`` 0,
- ``delay`` in 0, 1, 2, 5 rounds with ``loss`` 0,
- and the target point ``loss=0.3, delay=2``,

each over ``--seeds`` seeds. Cases: the examples (examples/scenarios/*.yaml);
generated formations (a 2-row block of ``n`` vehicles crossing an empty 32x32
map corner to corner, pi = 4 on a spanning tree, r = 1: a multi-hop range graph);
MovingAI random-32-32-10, scenarios random-1..5 with 10, 20 and 30 agents (MAPF
conventions, complete graph). The ``processes`` section times both backends on
the 20-agent instances.

Run: ``.venv/bin/python benchmarks/bench_distributed.py [--quick] [--sections sweep,processes]``.
Writes a JSON of every run (``--out``), prints the tables of docs/dpc.md and draws
``docs/dpc-distributed.png``. Every plan is checked by dpcopt's validator (through
``dpcopt.solve``); runs on a shared, loaded 2-core machine: times are indicative.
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
LOSSES = (0.0, 0.1, 0.3, 0.5)
DELAYS = (0, 1, 2, 5)
TARGET = (0.3, 2)


def movingai(index: int, count: int):
    return scenario_from_mapping(
        {
            "name": f"random-{index}-{count}",
            "map": {"file": str(MOVINGAI / "maps" / "random-32-32-10.map")},
            "agents": {
                "scen": str(MOVINGAI / "scens" / f"random-32-32-10-random-{index}.scen"),
                "count": count,
            },
        }
    )


def formation(n: int):
    """``n`` vehicles (even) in a 2-row block, 2 cells apart, crossing open water (32x32).

    Goals mirror the block in the opposite corner.
    """
    half = n // 2
    agents, names = [], []
    for row in range(2):
        for col in range(half):
            name = f"v{row * half + col}"
            names.append(name)
            gx, gy = 31 - 2 * (half - 1 - col), 29 + 2 * row
            agents.append({"name": name, "start": [2 * col, 2 * row], "goal": [gx, gy]})
    pairs = [[names[i], names[i + 1]] for i in range(half - 1)]
    pairs += [[names[half + i], names[half + i + 1]] for i in range(half - 1)]
    pairs.append([names[0], names[half]])  # a spanning tree: two rows joined at one end
    return scenario_from_mapping(
        {
            "name": f"formation-{n}",
            "map": {"size": [32, 32]},
            "moves": 8,
            "cost": "distance",
            "agents": agents,
            "constraints": {
                "separation": 1.0,
                "separation_check": "motion",
                "communication": {"distance": 4.0, "pairs": pairs},
            },
        }
    )


def cases(quick: bool):
    out = [
        ("example", p.stem, load_scenario(p))
        for p in sorted((REPO / "examples" / "scenarios").glob("*.yaml"))
    ]
    for n in (6, 8) if quick else (6, 8, 12):
        out.append(("formation", f"formation-{n}", formation(n)))
    if MOVINGAI.is_dir():
        for count in (10, 20) if quick else (10, 20, 30):
            for index in (1, 2) if quick else range(1, 6):
                out.append((f"movingai-{count}", f"random-{index}-{count}", movingai(index, count)))
    return out


def configs():
    seen = []
    for c in [(loss, 0) for loss in LOSSES] + [(0.0, d) for d in DELAYS] + [TARGET]:
        if c not in seen:
            seen.append(c)
    return seen


def sweep(args) -> list[dict]:
    rows = []
    for group, name, scenario in cases(args.quick):
        t0 = time.perf_counter()
        central = dpcopt.solve(scenario, method="dpc", time_limit=args.time_limit)
        central_time = time.perf_counter() - t0
        for loss, delay in configs():
            for seed in range(args.seeds):
                t0 = time.perf_counter()
                r = dpcopt.solve(
                    scenario, method="dpc", execution="distributed", loss=loss, delay=delay,
                    seed=seed, max_rounds=args.max_rounds, time_limit=args.time_limit,
                )  # fmt: skip
                m = r.extra["messages"]
                rows.append(
                    {
                        "group": group, "case": name, "agents": scenario.num_agents,
                        "loss": loss, "delay": delay, "seed": seed,
                        "status": r.status, "valid": r.success, "agreed": r.extra["agreed"],
                        "cost": r.cost, "central_cost": central.cost,
                        "central_status": central.status, "central_time": central_time,
                        "ratio": (r.cost / central.cost) if r.success and central.cost else None,
                        "rounds": m["rounds"], "sent": m["sent"], "lost": m["lost"],
                        "bytes": m["bytes"], "time": time.perf_counter() - t0,
                        "graph": r.extra["network"]["graph"], "diameter": r.extra["network"]["diameter"],
                    }
                )  # fmt: skip
                row = rows[-1]
                print(
                    f"{name:34s} loss={loss:<4} delay={delay} seed={seed} {row['status']:9s}"
                    f" ratio={row['ratio'] if row['ratio'] is None else round(row['ratio'], 4)}"
                    f" rounds={row['rounds']} sent={row['sent']} {row['time']:.2f}s",
                    file=sys.stderr,
                    flush=True,
                )
    return rows


def processes(args) -> list[dict]:
    rows = []
    if not MOVINGAI.is_dir():
        return rows
    for index in (1, 2) if args.quick else range(1, 6):
        scenario = movingai(index, 20)
        times = {}
        for backend in ("simulated", "processes"):
            t0 = time.perf_counter()
            r = dpcopt.solve(scenario, method="dpc", execution="distributed", backend=backend)
            times[backend] = (time.perf_counter() - t0, r)
        (ts, rs), (tp, rp) = times["simulated"], times["processes"]
        same = rs.paths == rp.paths and rs.extra["messages"] == rp.extra["messages"]
        rows.append(
            {"case": f"random-{index}-20", "simulated": ts, "processes": tp, "ratio": tp / ts, "identical": same,
             "status": rp.status}
        )  # fmt: skip
        print(
            f"random-{index}-20: simulated {ts:.2f}s processes {tp:.2f}s identical={same}",
            file=sys.stderr,
        )
    return rows


def _median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def tables(rows: list[dict], procs: list[dict]) -> str:
    out = []
    groups = sorted({r["group"] for r in rows}, key=lambda g: (g != "example", g))
    out.append(
        "| cases | loss | delay | valid | agreed | cost / centralised (median, worst) | rounds (median) | hops sent (median) | kB sent (median) |"
    )
    out.append("|---|---|---|---|---|---|---|---|---|")
    for g in groups:
        for loss, delay in configs():
            sel = [r for r in rows if r["group"] == g and r["loss"] == loss and r["delay"] == delay]
            if not sel:
                continue
            ratios = [r["ratio"] for r in sel if r["ratio"] is not None]
            worst = f"{(max(ratios) - 1) * 100:+.2f} %" if ratios else "-"
            med = _median(ratios)
            med_s = f"{(med - 1) * 100:+.2f} %" if med is not None else "-"
            out.append(
                f"| {g} ({len({r['case'] for r in sel})}) | {loss} | {delay} | {sum(r['valid'] for r in sel)}/{len(sel)}"
                f" | {sum(r['agreed'] for r in sel)}/{len(sel)} | {med_s}, {worst} | {_median([r['rounds'] for r in sel]):.0f}"
                f" | {_median([r['sent'] for r in sel]):.0f} | {_median([r['bytes'] for r in sel]) / 1000:.1f} |"
            )
    if procs:
        out.append("")
        out.append("| 20 agents | simulated s | processes s | ratio | identical run |")
        out.append("|---|---|---|---|---|")
        for p in procs:
            out.append(
                f"| {p['case']} | {p['simulated']:.2f} | {p['processes']:.2f} | {p['ratio']:.2f} | {p['identical']} |"
            )
    return "\n".join(out)


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")  # a script, not a library: no display
    import matplotlib.pyplot as plt

    groups = sorted({r["group"] for r in rows}, key=lambda g: (g != "example", g))
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), sharex="col")
    for col, (axis, fixed, values) in enumerate(
        (("loss", ("delay", 0), LOSSES), ("delay", ("loss", 0.0), DELAYS))
    ):
        for g in groups:
            pts = []
            for v in values:
                sel = [
                    r for r in rows if r["group"] == g and r[axis] == v and r[fixed[0]] == fixed[1]
                ]
                if sel:
                    pts.append(
                        (v, _median([r["rounds"] for r in sel]), _median([r["sent"] for r in sel]),
                         statistics.mean([r["ratio"] for r in sel if r["ratio"] is not None] or [1.0]))
                    )  # fmt: skip
            if not pts:
                continue
            xs = [p[0] for p in pts]
            axes[0, col].plot(xs, [p[1] for p in pts], marker="o", label=g)
            axes[1, col].plot(xs, [p[2] for p in pts], marker="o", label=g)
            axes[2, col].plot(
                xs, [None if p[3] is None else (p[3] - 1) * 100 for p in pts], marker="o", label=g
            )
        axes[0, col].set_ylabel("rounds (median)")
        axes[1, col].set_ylabel("hop transmissions (median)")
        axes[1, col].set_yscale("log")
        axes[2, col].set_ylabel("cost vs centralised (mean %)")
        axes[2, col].set_xlabel(f"{axis} ({fixed[0]} = {fixed[1]})")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("distributed DPC against message loss and delay (simulated backend)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer cases")
    p.add_argument("--sections", default="sweep,processes")
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--max-rounds", type=int, default=500)
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument("--out", default=str(HERE / "bench_distributed.json"))
    p.add_argument("--figure", default=str(REPO / "docs" / "dpc-distributed.png"))
    p.add_argument(
        "--replot", metavar="JSON", help="only redraw the figure and tables from a saved run"
    )
    args = p.parse_args()
    if args.replot:
        data = json.loads(Path(args.replot).read_text())
        figure(data["sweep"], Path(args.figure))
        print(tables(data["sweep"], data["processes"]))
        return
    sections = set(args.sections.split(","))
    rows = sweep(args) if "sweep" in sections else []
    procs = processes(args) if "processes" in sections else []
    Path(args.out).write_text(json.dumps({"sweep": rows, "processes": procs}, indent=1))
    if rows:
        figure(rows, Path(args.figure))
    print(tables(rows, procs))


if __name__ == "__main__":
    main()
