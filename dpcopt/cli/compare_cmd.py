"""``dpcopt compare SCENARIO --methods ...``: several methods, one table of gaps."""

from __future__ import annotations

import argparse
import json
import sys

from dpcopt.cli.common import EXIT_NO_PLAN, EXIT_PLAN
from dpcopt.cli.figures import save_plot
from dpcopt.errors import InputError, OptionError
from dpcopt.loading import load_scenario
from dpcopt.outputs import PLOT_SUFFIXES, check_outputs

__all__ = ["add_parser", "run", "DEFAULT_METHODS"]

DEFAULT_METHODS = "independent,dpc,lp,milp"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compare",
        help="run several methods and compare costs with the best proved bound",
        description="Run several methods on one scenario: status, cost, lower bound, gap to the "
        "best proved bound among all methods, time (exit 0: some method returned a valid plan; "
        "1: none did; 2: bad input).",
    )
    p.add_argument("scenario", help="scenario file (YAML or JSON, see SCENARIO.md)")
    p.add_argument(
        "--methods", default=DEFAULT_METHODS, help=f"comma-separated (default: {DEFAULT_METHODS})"
    )
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.add_argument("--plot", metavar="GAPS.png", help="draw cost and bound per method")
    p.add_argument("--time-limit", type=float, metavar="S", help="seconds per method")
    p.add_argument("--horizon", type=int, metavar="T", help="override the scenario's horizon")
    p.add_argument(
        "--energy",
        action="store_true",
        help="add plan energies and the QP relaxation's energy bound (formulations.qp_bound)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing plot file")
    p.add_argument("--quiet", "-q", action="store_true", help="no per-method lines on stderr")
    return p


def run(args: argparse.Namespace) -> int:
    from dpcopt.compare import compare_methods, comparison_table, parse_methods

    methods = parse_methods(args.methods)
    if args.time_limit is not None and not args.time_limit > 0:
        raise OptionError(
            "expected a number of seconds > 0", key="--time-limit", value=args.time_limit
        )
    scenario = load_scenario(args.scenario)
    outputs = check_outputs(
        {"--plot": args.plot},
        inputs=[args.scenario, *scenario.files],
        force=args.force,
        suffixes={"--plot": PLOT_SUFFIXES},
    )
    if args.horizon is not None:
        try:
            scenario = scenario.with_horizon(args.horizon)
        except InputError as exc:
            raise OptionError(exc.reason, key="--horizon", value=args.horizon) from None

    def notify(name: str) -> None:
        if not args.quiet:
            sys.stderr.write(f"dpcopt compare: running {name}...\n")

    comparison = compare_methods(
        scenario, methods, time_limit=args.time_limit, energy=args.energy, notify=notify
    )
    if args.json:
        print(json.dumps(comparison.to_dict(), indent=1))
    else:
        print(comparison_table(comparison))

    from dpcopt.plotting.compare import plot_gaps

    save_plot(outputs["--plot"], lambda: plot_gaps(comparison), option="--plot")
    success = any(r.status in ("optimal", "feasible") for r in comparison.rows)
    return EXIT_PLAN if success else EXIT_NO_PLAN
