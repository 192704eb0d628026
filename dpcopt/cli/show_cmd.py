"""``dpcopt show SCENARIO``: describe a scenario and draw it."""

from __future__ import annotations

import argparse

from dpcopt.cli.figures import save_plot
from dpcopt.graph import default_horizon, minimum_horizon
from dpcopt.loading import load_scenario
from dpcopt.outputs import PLOT_SUFFIXES, check_output

__all__ = ["add_parser", "run"]


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "show",
        help="describe a scenario and draw its map",
        description="Describe a scenario (map, agents, horizon, constraints) and, with --plot, "
        "draw the map, starts (circles), goals (stars) and communication pairs.",
    )
    p.add_argument("scenario", help="scenario file (YAML or JSON)")
    p.add_argument(
        "--plot", metavar="MAP.png", help="draw the map, starts, goals, communication pairs"
    )
    p.add_argument("--force", action="store_true", help="replace an existing plot file")
    return p


def run(args: argparse.Namespace) -> int:
    s = load_scenario(args.scenario)
    out = check_output(
        args.plot,
        option="--plot",
        inputs=[args.scenario, *s.files],
        force=args.force,
        suffixes=PLOT_SUFFIXES,
    )
    g = s.grid
    blocked = int((~g.free).sum())
    need = minimum_horizon(s)
    print(f"scenario    {s.name or args.scenario}")
    print(f"map         {g.width}x{g.height}, {blocked} blocked cells")
    print(f"agents      {s.num_agents}, moves {s.moves}, cost {s.cost}")
    print(
        f"horizon     {s.horizon if s.horizon is not None else f'not given (default {default_horizon(s)})'}"
        f"; fewest steps needed {int(need) if need != float('inf') else 'unreachable'}"
    )
    sep = f"r = {s.separation:g} ({s.separation_check})" if s.separation > 0 else "none"
    print(f"separation  {sep}")
    if not s.has_communication:
        print("communication none")
    for w in s.communication:
        when = "all steps" if w.last is None else f"steps {w.first}-{w.last}"
        pairs = ", ".join(f"{s.agents[a].name}-{s.agents[b].name}" for a, b in w.pairs)
        print(f"communication pi = {w.distance:g}, {when}: {pairs}")
    if out is not None:
        from dpcopt.plotting import plot_scenario

        save_plot(out, lambda: plot_scenario(s), option="--plot")
    return 0
