"""``dpcopt solve SCENARIO``: parse, solve, validate, print, save."""

from __future__ import annotations

import argparse
import sys
from typing import Any

import yaml

from dpcopt.cli.common import exit_code
from dpcopt.cli.figures import save_plot, write_animation
from dpcopt.errors import InputError, OptionError
from dpcopt.loading import load_scenario
from dpcopt.outputs import (
    ANIMATION_SUFFIXES,
    JSON_SUFFIXES,
    PLOT_SUFFIXES,
    check_outputs,
    write_output,
)
from dpcopt.readers import StrictLoader
from dpcopt.solve import METHODS, solve

__all__ = ["add_parser", "run", "parse_options"]


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "solve",
        help="plan paths for a scenario",
        description="Plan paths for every agent of a scenario and print the result "
        "(exit 0: a valid plan; 1: infeasible or unknown; 2: bad input).",
    )
    p.add_argument("scenario", help="scenario file (YAML or JSON, see SCENARIO.md)")
    p.add_argument(
        "--method", "-m", default="dpc", help=f"one of {', '.join(METHODS)} (default: dpc)"
    )
    p.add_argument("--json", action="store_true", help="print the plan JSON of the contract")
    p.add_argument("--out", metavar="PLAN.json", help="also write the plan JSON to this file")
    p.add_argument("--plot", metavar="PLAN.png", help="draw the plan")
    p.add_argument("--animate", metavar="PLAN.gif", help="animate the plan (GIF, Pillow writer)")
    p.add_argument("--plot-history", metavar="FILE.png", help="draw DPC's convergence history")
    p.add_argument("--step-labels", action="store_true", help="label each step on the plot")
    p.add_argument("--time-limit", type=float, metavar="S", help="seconds the method may take")
    p.add_argument("--horizon", type=int, metavar="T", help="override the scenario's horizon")
    p.add_argument(
        "--memory-limit",
        type=float,
        metavar="GB",
        help="refuse a solve whose estimated memory exceeds this (default 4 GB)",
    )
    p.add_argument(
        "--option",
        "-o",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a method option, e.g. -o seed=3 -o update=synchronous (repeatable)",
    )
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")
    p.add_argument(
        "--verbose", action="store_true", help="the solver's raw log on stderr (milp, lp)"
    )
    return p


def parse_options(items: list[str]) -> dict[str, Any]:
    """``["seed=3", "update=synchronous"]`` -> ``{"seed": 3, "update": "synchronous"}``.

    Values are read as YAML scalars (numbers, booleans, lists).

    Examples
    --------
    >>> parse_options(["seed=3", "mip_gap=1e-2", "improve=false", "update=synchronous"])
    {'seed': 3, 'mip_gap': 0.01, 'improve': False, 'update': 'synchronous'}
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise OptionError("expected KEY=VALUE", key="--option", value=item)
        try:
            # the project's loader: YAML 1.2 floats, so -o mip_gap=1e-3 is a number
            out[key.strip()] = yaml.load(value, Loader=StrictLoader) if value.strip() else None  # noqa: S506
        except yaml.YAMLError:
            out[key.strip()] = value
    return out


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    outputs = check_outputs(
        {
            "--out": args.out,
            "--plot": args.plot,
            "--animate": args.animate,
            "--plot-history": args.plot_history,
        },
        inputs=[args.scenario, *scenario.files],
        force=args.force,
        suffixes={
            "--out": JSON_SUFFIXES,
            "--plot": PLOT_SUFFIXES,
            "--animate": ANIMATION_SUFFIXES,
            "--plot-history": PLOT_SUFFIXES,
        },
    )
    if args.horizon is not None:
        try:
            scenario = scenario.with_horizon(args.horizon)
        except InputError as exc:
            raise OptionError(exc.reason, key="--horizon", value=args.horizon) from None
    options = parse_options(args.option)
    if args.time_limit is not None:
        options["time_limit"] = args.time_limit
    if args.memory_limit is not None:
        options["memory_limit"] = args.memory_limit
    options.setdefault("progress", not args.quiet and sys.stderr.isatty())
    if args.verbose:
        from dpcopt.solve import method_options

        if "verbose" in method_options(args.method):  # milp, lp: the raw solver log
            options["verbose"] = True
    result = solve(scenario, method=args.method, **options)

    if args.json:
        print(result.to_json())
    else:
        from dpcopt.summary import summarize

        print(summarize(scenario, result))
    text = result.to_json(indent=1) + "\n"
    write_output(outputs["--out"], lambda p: p.write_text(text, encoding="utf-8"), option="--out")
    save_plot(outputs["--plot"], lambda: _plot(scenario, result, args.step_labels), option="--plot")
    if outputs["--animate"] is not None:
        if result.paths is None:
            sys.stderr.write(
                f"dpcopt solve: {result.status}, no plan to animate; --animate skipped\n"
            )
        else:
            from dpcopt.plotting import animate_plan

            write_animation(
                outputs["--animate"],
                lambda p, progress: animate_plan(
                    scenario, result, p, title=_title(result), progress=progress
                ),
                option="--animate",
                quiet=args.quiet,
            )
    if outputs["--plot-history"] is not None:
        history = result.extra.get("history")
        if not history:
            sys.stderr.write(
                f"dpcopt solve: method {args.method!r} keeps no history; --plot-history skipped\n"
            )
        else:
            from dpcopt.plotting import plot_history, plot_protocol_history

            # DPC run as a protocol keeps rounds, violation, cost and traffic per round
            draw = (
                plot_protocol_history
                if result.extra.get("execution") == "distributed"
                else plot_history
            )
            save_plot(outputs["--plot-history"], lambda: draw(history), option="--plot-history")
    return exit_code(result)


def _title(result) -> str:
    cost = "-" if result.cost is None else f"{result.cost:.3f}"
    return f"{result.method}: {result.status}, cost {cost}"


def _plot(scenario, result, step_labels: bool):
    from dpcopt.plotting import plot_plan, plot_scenario

    if result.paths is None:
        ax = plot_scenario(scenario)
        ax.set_title(f"{ax.get_title()} — {result.status}, no plan")
    else:
        ax = plot_plan(
            scenario,
            result,
            step_labels=step_labels,
            trajectory=result.trajectory,
        )
        ax.set_title(f"{ax.get_title()}\n{_title(result)}")
    return ax
