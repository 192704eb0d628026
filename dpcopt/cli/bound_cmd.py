"""``dpcopt bound SCENARIO [--methods ...] [--time-limit S] [--json]``: proved lower bounds.

Prints the best proved lower bound on the optimal cost at the scenario's
horizon and every bound computed (:func:`dpcopt.certify.lower_bounds`).
Exit codes: 0 with a bound, 1 when the scenario is proved infeasible, 2 bad
input (raised as :class:`~dpcopt.errors.InputError`, printed by :func:`dpcopt.cli.main`).
"""

from __future__ import annotations

import argparse
import math

from dpcopt.certify import DEFAULT_METHODS, METHODS, lower_bounds
from dpcopt.errors import OptionError
from dpcopt.loading import load_scenario

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bound",
        help="prove a lower bound on the optimal cost",
        description="Prove lower bounds on the optimal cost of a scenario (independent,"
        " pairwise, Lagrangian, column generation, LP relaxation) and print the best; exit 0 with a bound,"
        " 1 if the scenario is proved infeasible, 2 on bad input.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (.yaml, .yml or .json)")
    p.add_argument(
        "--methods",
        nargs="+",
        metavar="M",
        default=list(DEFAULT_METHODS),
        help=f"bounds to compute, among {', '.join(METHODS)} (default: {' '.join(DEFAULT_METHODS)})",
    )
    p.add_argument("--time-limit", type=float, metavar="S", help="seconds for all bounds")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    return p


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.time_limit is not None and not (args.time_limit > 0 and math.isfinite(args.time_limit)):
        raise OptionError("expected seconds > 0", key="--time-limit", value=args.time_limit)
    methods = tuple(m for item in args.methods for m in item.split(",") if m)
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        raise OptionError(
            f"expected some of {', '.join(METHODS)}", key="--methods", value=(bad or [""])[0]
        )
    report = lower_bounds(scenario, methods=methods, time_limit=args.time_limit)
    if args.json:
        print(report.to_json())
    elif report.infeasible:
        print(f"infeasible: {report.message}")
    else:
        shown = ", ".join(
            f"{k} {v:.10g}" if v is not None else f"{k} n/a" for k, v in report.bounds.items()
        )
        print(
            f"lower bound {report.lower_bound:.10g} ({report.bound_source}) at horizon"
            f" {report.horizon}; {shown}; {report.solve_time:.2f} s"
        )
    return 1 if report.infeasible else 0
