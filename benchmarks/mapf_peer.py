"""The MAPF peer for DPC's benchmarks: pymapf's CBS, run in a subprocess with a hard timeout.

pymapf (``pip install pymapf``, the ``bench`` extra) is a pure-Python MAPF
toolbox; its CBS is optimal for the sum of costs under the MAPF conventions
(vertex and swap conflicts), the same rules as dpcopt's ``steps`` check with
``r = 1``. CBS is exponential in the number of conflicts, so each run gets a
time limit inside CBS and, in case a single low-level search hangs, a hard
timeout on the subprocess.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from typing import Any

from dpcopt.scenario import Scenario
from dpcopt.validate import validate_plan

__all__ = ["peer_available", "solve_cbs"]


def peer_available() -> bool:
    try:
        import pymapf  # noqa: F401
    except ImportError:
        return False
    return True


def _cbs_worker(
    blocked: list[list[int]], agents: list[tuple], time_limit: float, queue: mp.Queue
) -> None:
    import pymapf

    problem = pymapf.MAPFProblem(
        pymapf.GridMap(blocked), [pymapf.Agent(name, start, goal) for name, start, goal in agents]
    )
    start = time.perf_counter()
    solution = pymapf.solve(problem, "cbs", time_limit=time_limit, max_expansions=10**9)
    elapsed = time.perf_counter() - start
    if solution is None:
        queue.put({"time": elapsed, "paths": None})
    else:
        queue.put({"time": elapsed, "paths": {n: list(p) for n, p in solution.paths.items()}})


def solve_cbs(scenario: Scenario, *, time_limit: float) -> dict[str, Any]:
    """Run pymapf's CBS on a MAPF-convention scenario.

    Returns a dict with ``status`` ("solved", "timeout" or "error"), ``time``
    (seconds inside CBS, or the wall time spent on a failed run), ``cost``
    (sum of costs, checked by dpcopt's validator) and ``valid``.
    """
    if scenario.moves != 4 or scenario.separation_check != "steps" or scenario.cost != "time":
        raise ValueError("CBS solves the MAPF conventions only (4 moves, time cost, steps check)")
    blocked = (~scenario.grid.free).astype(int).tolist()
    # pymapf cells are (row, column); dpcopt's are (x, y) = (column, row).
    agents = [(a.name, (a.start[1], a.start[0]), (a.goal[1], a.goal[0])) for a in scenario.agents]
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_cbs_worker, args=(blocked, agents, time_limit, queue), daemon=True)
    start = time.perf_counter()
    proc.start()
    try:
        out = queue.get(timeout=time_limit + 15.0)
    except Exception:  # queue.Empty, or the worker died
        out = None
    finally:
        proc.join(timeout=1.0)
        if proc.is_alive():
            proc.kill()
            proc.join()
    wall = time.perf_counter() - start
    if out is None:
        return {"status": "error", "time": wall, "cost": None, "valid": None}
    if out["paths"] is None:
        return {"status": "timeout", "time": out["time"], "cost": None, "valid": None}
    horizon = max(len(p) for p in out["paths"].values()) - 1
    paths = {}
    for name, p in out["paths"].items():
        cells = [(c[1], c[0]) for c in p]
        paths[name] = cells + [cells[-1]] * (horizon + 1 - len(cells))
    check = validate_plan(scenario, paths, horizon=horizon)
    return {
        "status": "solved",
        "time": out["time"],
        "cost": float(check.cost) if check.cost is not None else float("nan"),
        "valid": check.valid,
        "horizon": horizon,
    }


if __name__ == "__main__":  # a smoke run: python benchmarks/mapf_peer.py
    from dpcopt.scenario import Agent, GridMap

    s = Scenario(
        grid=GridMap.from_rows(["@@..@@", "......"]),
        agents=(Agent("a", (0, 1), (5, 1)), Agent("b", (5, 1), (0, 1))),
        moves=4,
        cost="time",
        separation=1.0,
        separation_check="steps",
    )
    print(solve_cbs(s, time_limit=5.0))
