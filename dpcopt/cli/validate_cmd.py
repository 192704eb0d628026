"""``dpcopt validate SCENARIO PLAN.json [--json]``: check a plan with the independent validator.

Exit codes: 0 a valid plan, 1 an invalid one, 2 bad input (raised as
:class:`~dpcopt.errors.InputError` and printed by :func:`dpcopt.cli.main`).
A plan whose cells are not cells at all (NaN, text, 1.5, three numbers...) is
bad input, not an invalid plan: it is malformed, so the verdict is exit 2.
"""

from __future__ import annotations

import argparse
import json
import math

from dpcopt.errors import PlanError
from dpcopt.loading import load_scenario
from dpcopt.plan_io import read_plan_json
from dpcopt.validate import PlanCheck, validate_plan

__all__ = ["add_parser", "run", "summary"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "validate",
        help="check a plan against a scenario",
        description="Check a plan (the JSON of `dpcopt solve --json`) against every rule of the"
        " scenario contract; exit 0 if valid, 1 if not, 2 on bad input.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (.yaml, .yml or .json)")
    p.add_argument(
        "plan", metavar="PLAN.json", help="plan file, as printed by `dpcopt solve --json`"
    )
    p.add_argument("--json", action="store_true", help="print the verdict as one JSON object")
    return p


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    plan = read_plan_json(args.plan, scenario)
    check = validate_plan(scenario, plan["paths"], horizon=plan["horizon"])
    malformed = [v for v in check.violations if v.kind == "malformed"]
    if malformed:
        v = malformed[0]
        where = f"[{v.step}]" if v.step is not None else ""
        more = f" ({len(malformed)} malformed in all)" if len(malformed) > 1 else ""
        raise PlanError(
            f"malformed plan: {v.detail}{more}", file=args.plan, key=f"paths.{v.agents[0]}{where}"
        )
    if args.json:
        print(json.dumps(check.to_dict()))
    else:
        print(summary(check))
    return 0 if check.valid else 1


def summary(check: PlanCheck) -> str:
    """The readable verdict: one line per violation, or the valid plan's cost and horizon."""
    costs = (
        f"cost {_num(check.cost)} (distance {_num(check.cost_distance)},"
        f" time {_num(check.cost_time)}), horizon {check.horizon}"
    )
    if check.valid:
        return f"valid plan, {costs}"
    lines = [str(v) for v in check.violations]
    n = len(lines)
    lines.append(f"invalid plan: {n} violation{'s' if n != 1 else ''}")
    return "\n".join(lines)


def _num(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.10g}"
