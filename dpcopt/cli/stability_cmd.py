"""dpcopt stability: does the formation law converge on this topology, and from which gain?

Reads a topology file, or a scenario: with a ``control:`` section, the
topology and leader pinning the controller runs (every form ``control.topology``
accepts; a range topology by its links at the start positions), else its
communication pairs (undirected; a ``schedule`` gives a switching topology).
Prints the three gain thresholds of the consensus loop on ``L``, those of the
pinned loop on ``L + B`` when a leader is pinned, and the verdicts at
``--gamma`` (see ``docs/stability.md``). With ``--plan PLAN.json`` the pinning
is the one ``dpcopt simulate --plan PLAN.json`` runs (every agent with
``control.plan.followers: paths``). Exit code 0 when the analysis ran,
whatever the verdict; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from dpcopt.cli.figures import save_plot
from dpcopt.control.stability import ScenarioLoop, scenario_loop
from dpcopt.errors import InputError
from dpcopt.formation.stability import PinnedLoopReport, StabilityReport
from dpcopt.formation.switching import SwitchingStabilityReport
from dpcopt.formation.topology_files import load_topology
from dpcopt.outputs import PLOT_SUFFIXES, check_output

__all__ = ["add_parser", "run"]


def _gain(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "stability",
        help="gain thresholds and eigenvalues of the consensus/formation law",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("scenario", nargs="?", metavar="SCENARIO", help="scenario file (YAML or JSON)")
    p.add_argument("--topology", metavar="FILE", help="topology file instead of a scenario")
    p.add_argument(
        "--plan",
        metavar="PLAN.json",
        help="analyse the loop dpcopt simulate --plan runs with this plan (its pinning)",
    )
    p.add_argument(
        "--gamma",
        type=_gain,
        metavar="G",
        help="velocity gain (default: control.gamma of the scenario, else 2 x the exact threshold, or 1)",
    )
    p.add_argument("--beta", type=_gain, default=0.0, metavar="B", help="absolute damping")
    p.add_argument(
        "--numeric",
        choices=("auto", "gamma-matrix", "sigma-formula"),
        default="auto",
        help="how the numeric threshold is computed",
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--plot", metavar="PNG", help="write the eigenvalue and gain plot here")
    p.add_argument("--force", action="store_true", help="replace an existing plot file")
    return p


def _load(args: argparse.Namespace) -> ScenarioLoop:
    """The topology, the gain (``--gamma``, else ``control.gamma``) and the controller's pinning."""
    if (args.scenario is None) == (args.topology is None):
        raise InputError("expected a SCENARIO or --topology FILE, not both or neither", key="input")
    if args.topology is not None:
        if args.plan is not None:
            raise InputError("--plan needs a SCENARIO, not --topology", key="--plan")
        return ScenarioLoop(load_topology(args.topology), args.gamma, None, "topology file")
    from dpcopt.loading import load_scenario
    from dpcopt.plan_io import read_plan

    scenario = load_scenario(args.scenario)
    plan = None if args.plan is None else read_plan(args.plan, scenario)
    return scenario_loop(scenario, gamma=args.gamma, plan=plan)


def _fmt(value: float | None) -> str:
    return "none (no spanning tree)" if value is None else f"{value:.6g}"


def _summary_lines(r: StabilityReport, indent: str = "") -> list[str]:
    k = len(r.agents)
    tree = f"yes (roots: {', '.join(r.roots)})" if r.spanning_tree else "NO"
    numeric = f"numeric  bisection, {r.numeric_method}:"
    lines = [
        f"{indent}{k} agents; directed spanning tree: {tree}",
        f"{indent}consensus loop on L, gain thresholds (beta = {r.beta:g}):",
        f"{indent}  {'paper    sqrt(2/-Re mu), sufficient only:':<42} {_fmt(r.gamma_paper)}",
        f"{indent}  {'exact    closed form, stable above it:':<42} {_fmt(r.gamma_exact)}",
        f"{indent}  {numeric:<42} {_fmt(r.gamma_numeric)}",
    ]
    how = "given" if r.gamma_given else "default: 2 x exact, or 1"
    verdict = "STABLE (consensus)" if r.stable else "NOT stable"
    if not r.spanning_tree:
        verdict += " (no directed spanning tree: no gain gives consensus)"
    rate = "" if r.max_real_nonzero is None else f", largest nonzero Re = {r.max_real_nonzero:.4g}"
    lines.append(f"{indent}at gamma = {r.gamma:g} ({how}): {verdict}{rate}")
    if r.pinned is not None:
        lines += _pinned_lines(r.pinned, r.gamma, indent)
    return lines


def _pinned_lines(p: PinnedLoopReport, gamma: float, indent: str) -> list[str]:
    who = ", ".join(f"{a} (b = {b:g})" for a, b in zip(p.pinned_agents, p.pinning[p.pinning > 0]))
    numeric = f"numeric  bisection, {p.numeric_method}:"
    missing = "none (an agent hears no pinned agent)"
    lines = [
        f"{indent}pinned loop on L + B (what the controller runs; pinned: {who}):",
        f"{indent}  {'exact    closed form, stable above it:':<42} "
        + (missing if p.gamma_exact is None else f"{p.gamma_exact:.6g}"),
        f"{indent}  {numeric:<42} "
        + (missing if p.gamma_numeric is None else f"{p.gamma_numeric:.6g}"),
    ]
    verdict = "STABLE (tracks the reference)" if p.stable else "NOT stable"
    if not p.reached:
        verdict += " (some agent hears no pinned agent: no gain makes its error vanish)"
    rate = "" if p.max_real is None else f", largest Re = {p.max_real:.4g}"
    lines.append(f"{indent}pinned loop at gamma = {gamma:g}: {verdict}{rate}")
    return lines


def _window(t0: float, t1: float) -> str:
    return f"[{t0:g}, {'end' if math.isinf(t1) else f'{t1:g}'}]"


def _switching_lines(s: SwitchingStabilityReport) -> list[str]:
    lines = [f"switching topology, {len(s.windows)} modes:"]
    for t0, t1, r in s.windows:
        lines.append(f"mode {_window(t0, t1)}:")
        lines += _summary_lines(r, indent="  ")
    lines.append("union graph:")
    lines += _summary_lines(s.union, indent="  ")
    verdict = "yes" if s.stable else "NO"
    lines.append(f"every mode stable: {verdict}. {s.note}")
    return lines


def _sources(given: ScenarioLoop) -> dict[str, str | None]:
    """The JSON keys that say which loop was analysed."""
    return {
        "topology_source": given.source,
        "pinning_source": given.pinning_source,
        "pinning_note": given.note,
    }


def run(args: argparse.Namespace) -> int:
    given = _load(args)
    plot = check_output(
        args.plot,
        option="--plot",
        inputs=[args.scenario, args.topology, args.plan],
        force=args.force,
        suffixes=PLOT_SUFFIXES,
    )
    report = given.analyze(beta=args.beta, numeric=args.numeric)
    if isinstance(report, SwitchingStabilityReport):
        lines = _switching_lines(report)
    else:
        lines = _summary_lines(report)
    head = [f"topology from {given.source}", f"pinning: {given.pinning_source}"]
    lines[:0] = head + ([] if given.note is None else [f"note: {given.note}"])
    if plot is not None:
        from dpcopt.plotting import plot_stability

        save_plot(plot, lambda: plot_stability(report), option="--plot")
    if args.json:
        print(json.dumps({**report.to_dict(), **_sources(given)}))
    else:
        print("\n".join(lines))
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0
