"""``dpcopt simulate SCENARIO``: formation control of the scenario's team, metrics out.

Exit codes: 0 the run kept every pair at least ``r`` apart and no agent
entered an obstacle; 1 it did not (a separation breach or an obstacle
entry, reported in the metrics), or ``--strict`` refused an invalid plan;
2 bad input.

A ``--plan`` is first checked by the independent validator
(:func:`dpcopt.validate.validate_plan`): a malformed one (cells that are not
two integers, paths of unequal length, ...) is bad input; a well-formed one
that breaks the scenario's rules (a jump, a blocked cell, a separation...)
gets a one-line warning on stderr and is simulated, or with ``--strict`` is
refused with exit 1, the code ``dpcopt validate`` gives an invalid plan.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from dpcopt.cli.figures import save_plot, write_animation
from dpcopt.loading import load_scenario
from dpcopt.outputs import ANIMATION_SUFFIXES, PLOT_SUFFIXES, check_outputs

__all__ = ["add_parser", "run", "format_summary"]

PROGRESS_MIN_STEPS = 20_000  # shorter runs finish before a bar is worth drawing


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "simulate",
        help="simulate formation control with estimation and collision avoidance",
        description="Simulate the scenario's control: section (docs/control.md): leader and "
        "followers with distributed position estimation and collision avoidance. "
        "Exit 0: no separation breach and no obstacle entered; 1: there was one (or --strict "
        "refused an invalid plan); 2: bad input.",
    )
    p.add_argument("scenario", help="scenario file with a control: section (YAML or JSON)")
    p.add_argument(
        "--plan",
        metavar="PLAN.json",
        help="track the paths of this plan (output of dpcopt solve --json)",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse (exit 1) a plan that the validator finds invalid; default: warn and simulate",
    )
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--plot", metavar="OUT.png", help="draw trajectories and tracking errors")
    p.add_argument("--animate", metavar="OUT.gif", help="write an animation (Pillow writer)")
    p.add_argument("--lq", action="store_true", help="add the LQ cost of eq. (11) to the metrics")
    p.add_argument("--force", action="store_true", help="replace existing output files")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")
    return p


def format_summary(metrics: dict[str, Any]) -> str:
    """A few human-readable lines of the metrics."""

    def num(v: Any, unit: str = "") -> str:
        return "-" if v is None else f"{v:.3f}{unit}" if isinstance(v, float) else f"{v}{unit}"

    lines = [
        f"approach time      {num(metrics['approach_time'], ' s')} "
        f"(tracking error <= {metrics['approach_tolerance']:g} m from then on)",
        f"min distance       {num(metrics['min_distance'], ' m')} (r = {metrics['separation']:g} m)"
        f", breaches {metrics['breaches']}",
        f"settled distances  {num(metrics['min_distance_settled'], ' m')} .. "
        f"{num(metrics['max_distance_settled'], ' m')} (from t = {num(metrics['settle_time'], ' s')})",
    ]
    if metrics["obstacles"]:
        lines.append(
            f"obstacles          {metrics['obstacles']}, min clearance "
            f"{num(metrics['min_obstacle_clearance'], ' m')}, breaches "
            f"{metrics['obstacle_breaches']}, entries {metrics['obstacle_entries']}"
        )
    lines.append("tracking error (desired - true, m):")
    for name, rows in metrics["tracking_error"].items():
        cells = "  ".join(f"t={r[0]:g}: " + ", ".join(f"{v:+.2f}" for v in r[1:]) for r in rows)
        lines.append(f"  {name:<10} {cells}")
    if "lq_cost" in metrics:
        lines.append(
            f"LQ cost            {num(metrics['lq_cost'])} "
            f"(optimal {num(metrics.get('lq_optimal'))})"
        )
    lines.append(
        f"simulated {metrics['duration']:g} s in {metrics['steps']} steps, "
        f"{metrics['wall_time']:.2f} s wall"
    )
    return "\n".join(lines)


def _input_files(scenario, args: argparse.Namespace) -> list:
    """Every file this run reads: never an output."""
    files = [args.scenario, args.plan, *scenario.files]
    topology = (scenario.control or {}).get("topology")
    if isinstance(topology, dict) and isinstance(topology.get("file"), str):
        files.append(Path(args.scenario).parent / topology["file"])
    return files


def _plan_is_valid(scenario, plan: dict, args: argparse.Namespace) -> bool:
    """Check the plan with the independent validator; one line on stderr when it is invalid."""
    from dpcopt.validate import validate_plan

    check = validate_plan(scenario, {name: cells.tolist() for name, cells in plan.items()})
    if check.valid:
        return True
    n = len(check.violations)
    found = f"{n} violation{'s' if n != 1 else ''}, first: {check.violations[0]}"
    where = f"{args.plan}: invalid plan for {args.scenario} ({found})"
    if args.strict:
        line = f"dpcopt simulate: {where}; refused (--strict), `dpcopt validate` lists them all"
    else:
        line = f"dpcopt simulate: warning: {where}; simulating it anyway (--strict refuses it)"
    sys.stderr.write(" ".join(line.split()) + "\n")
    return False


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    outputs = check_outputs(
        {"--plot": args.plot, "--animate": args.animate},
        inputs=_input_files(scenario, args),
        force=args.force,
        suffixes={"--plot": PLOT_SUFFIXES, "--animate": ANIMATION_SUFFIXES},
    )
    plot, anim = outputs["--plot"], outputs["--animate"]
    from dpcopt.control import config_from_scenario, run_metrics, simulate
    from dpcopt.plan_io import read_plan
    from dpcopt.result import jsonable

    plan = read_plan(args.plan, scenario) if args.plan else None
    config = config_from_scenario(scenario, plan=plan)
    plan_valid = None if plan is None else _plan_is_valid(scenario, plan, args)
    if plan_valid is False and args.strict:
        return 1
    bar = None
    if not args.quiet and config.num_steps >= PROGRESS_MIN_STEPS:
        from tqdm import tqdm

        bar = tqdm(
            total=config.num_steps,
            unit="step",
            file=sys.stderr,
            leave=False,
            disable=None,
            desc="simulate",
        )
    try:
        result = simulate(config, progress=bar.update if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    metrics = run_metrics(result)
    if args.plan:
        metrics["plan"] = str(args.plan)
        metrics["plan_valid"] = plan_valid
    if args.lq:
        from dpcopt.formation.lq import lq_summary

        metrics.update(lq_summary(result))
    save_plot(plot, result.plot, option="--plot")
    if anim is not None:
        from dpcopt.plotting import animate_simulation

        write_animation(
            anim,
            lambda p, progress: animate_simulation(result, p, progress=progress),
            option="--animate",
            quiet=args.quiet,
        )
    if args.json:
        print(json.dumps(jsonable(metrics)))
    else:
        print(format_summary(metrics))
    return 0 if metrics["breaches"] == 0 and metrics["obstacle_entries"] == 0 else 1
