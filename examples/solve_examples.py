"""Solve every example scenario with every grid method and check the results.

    python examples/solve_examples.py [--methods independent,dpc,lp,milp] [--time-limit 60]

For each scenario: every returned plan passes the independent validator, the
bounds are ordered (independent <= LP <= MILP optimum <= every valid plan's
cost), and a table of status, cost, bound and time is printed. Exits 1 if a
check fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import dpcopt
from dpcopt.validate import validate_plan

HERE = Path(__file__).resolve().parent
TOL = 1e-6


def check(scenario, results) -> list[str]:
    problems = []
    for r in results.values():
        if r.paths is not None and r.success:
            if not validate_plan(scenario, dict(r.paths), horizon=r.horizon).valid:
                problems.append(f"{r.method}: plan is invalid but {r.status}")
        if r.success and r.lower_bound is not None and r.lower_bound > r.cost + TOL:
            problems.append(f"{r.method}: bound {r.lower_bound} above cost {r.cost}")
    bounds = [
        r.lower_bound
        for r in results.values()
        if r.lower_bound is not None and r.status != "infeasible"
    ]
    best_bound = max(bounds, default=None)
    for r in results.values():
        if r.success and best_bound is not None and r.cost < best_bound - TOL:
            problems.append(f"{r.method}: cost {r.cost} below the proved bound {best_bound}")
    lp, milp = results.get("lp"), results.get("milp")
    if (
        lp is not None
        and milp is not None
        and milp.status == "optimal"
        and lp.lower_bound is not None
    ):
        if lp.lower_bound > milp.cost + TOL:
            problems.append(f"LP bound {lp.lower_bound} above the MILP optimum {milp.cost}")
    return problems


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default="independent,dpc,lp,milp")
    ap.add_argument("--time-limit", type=float, default=60.0)
    args = ap.parse_args()
    failed = False
    for path in sorted((HERE / "scenarios").glob("*.yaml")):
        scenario = dpcopt.load_scenario(path)
        if (
            scenario.control is not None
            and not scenario.has_communication
            and scenario.separation == 0
        ):
            continue  # a control-only example
        results = {
            m: dpcopt.solve(scenario, method=m, time_limit=args.time_limit)
            for m in args.methods.split(",")
        }
        print(f"\n{path.name}")
        for m, r in results.items():
            cost = "-" if r.cost is None else f"{r.cost:9.3f}"
            bound = "-" if r.lower_bound is None else f"{r.lower_bound:9.3f}"
            print(
                f"  {m:12s} {r.status:10s} cost {cost:>9s}  bound {bound:>9s}  {r.solve_time:7.2f} s"
            )
        for p in check(scenario, results):
            failed = True
            print(f"  CHECK FAILED: {p}")
    print("\nall checks passed" if not failed else "\nsome checks FAILED")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
