"""dpcopt stability: does the formation law converge on this topology, and from which gain?

Reads a scenario (its communication pairs, undirected; a ``schedule`` gives
a switching topology) or a topology file, prints the three gain thresholds
and the verdict at ``--gamma`` (see ``docs/stability.md``). Exit code 0 when
the analysis ran, whatever the verdict; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from dpcopt.errors import InputError
from dpcopt.outputs import PLOT_SUFFIXES, check_output, write_output
from dpcopt.stability import (
    StabilityReport,
    SwitchingStabilityReport,
    analyze,
    analyze_switching,
)
from dpcopt.topology import (
    SwitchingTopology,
    Topology,
    load_topology,
    switching_topology_from_scenario,
    topology_from_mapping,
    topology_from_scenario,
)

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


def _load(args: argparse.Namespace) -> tuple[Topology | SwitchingTopology, float | None]:
    """The topology to analyse and the gain: ``--gamma``, else the scenario's ``control.gamma``."""
    if (args.scenario is None) == (args.topology is None):
        raise InputError("expected a SCENARIO or --topology FILE, not both or neither", key="input")
    if args.topology is not None:
        return load_topology(args.topology), args.gamma
    from dpcopt.loading import load_scenario

    scenario = load_scenario(args.scenario)
    gamma = args.gamma
    if gamma is None:
        given = (scenario.control or {}).get("gamma")
        if isinstance(given, (int, float)) and not isinstance(given, bool):
            gamma = float(given)
    control = _control_topology(scenario)
    if control is not None:
        return control, gamma
    if scenario.is_scheduled:
        return switching_topology_from_scenario(scenario), gamma
    return topology_from_scenario(scenario), gamma


def _control_topology(scenario) -> Topology | SwitchingTopology | None:
    """The topology the controller uses, when the scenario's control: section gives one.

    Range-based switching has no fixed graph to analyse; the communication
    pairs are used then, as for scenarios without a control section.
    """
    spec = (scenario.control or {}).get("topology")
    if not isinstance(spec, dict) or "range" in spec:
        return None
    if "file" in spec:
        base = Path(scenario.source).parent if scenario.source else Path.cwd()
        return load_topology(base / spec["file"])
    data = dict(spec)
    data.setdefault("agents", list(scenario.agent_names))
    return topology_from_mapping(data, file=scenario.source)


def _fmt(value: float | None) -> str:
    return "none (no spanning tree)" if value is None else f"{value:.6g}"


def _summary_lines(r: StabilityReport, indent: str = "") -> list[str]:
    k = len(r.agents)
    tree = f"yes (roots: {', '.join(r.roots)})" if r.spanning_tree else "NO"
    numeric = f"numeric  bisection, {r.numeric_method}:"
    lines = [
        f"{indent}{k} agents; directed spanning tree: {tree}",
        f"{indent}gain thresholds (beta = {r.beta:g}):",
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


def run(args: argparse.Namespace) -> int:
    topology, gamma = _load(args)
    plot = check_output(
        args.plot,
        option="--plot",
        inputs=[args.scenario, args.topology],
        force=args.force,
        suffixes=PLOT_SUFFIXES,
    )
    if isinstance(topology, SwitchingTopology):
        report: StabilityReport | SwitchingStabilityReport = analyze_switching(
            topology, gamma=gamma, beta=args.beta, numeric=args.numeric
        )
        lines = _switching_lines(report)
        labelled = [
            (f"[{t0:g}, {'end' if math.isinf(t1) else f'{t1:g}'}]", r)
            for t0, t1, r in report.windows
        ] + [("union", report.union)]
    else:
        report = analyze(topology, gamma=gamma, beta=args.beta, numeric=args.numeric)
        lines = _summary_lines(report)
        labelled = [("", report)]
    if plot is not None:
        from dpcopt.analysis.plots import stability_figure

        write_output(
            plot, lambda p: stability_figure(labelled).savefig(p, dpi=120), option="--plot"
        )
    if args.json:
        print(json.dumps(report.to_dict()))
    else:
        print("\n".join(lines))
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0
