"""``dpcopt generate FAMILY --out DIR``: write a seeded family of constrained scenarios.

The same generator as the suite file's ``generate:`` entry (see
:mod:`dpcopt.generate.families` for the keys). Every file written loads with
:func:`dpcopt.load_scenario`; no existing file is overwritten.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from dpcopt.generate import FAMILIES

    p = subparsers.add_parser(
        "generate",
        help="write seeded scenario families (formation, chain, relay, switching)",
        description="Write COUNT scenarios per agent count as DIR/<family>-<index>.yaml: a team"
        " with a communication distance and a separation, placed in range at start and goal.",
    )
    p.add_argument(
        "family", choices=FAMILIES, metavar="FAMILY", help=f"one of {', '.join(FAMILIES)}"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the scenario files")
    p.add_argument("--map", metavar="MAP", help="a MovingAI .map file (default: random grids)")
    p.add_argument(
        "--size", type=int, nargs=2, metavar=("W", "H"), help="random grid size (default 16 16)"
    )
    p.add_argument(
        "--obstacles", type=float, metavar="F", help="random grid blocked fraction (default 0.1)"
    )
    p.add_argument("--agents", type=int, nargs="+", metavar="N", help="agent counts (default 4)")
    p.add_argument("--communication", type=float, metavar="D", help="link distance (default 3)")
    p.add_argument("--separation", type=float, metavar="R", help="separation distance (default 1)")
    p.add_argument("--count", type=int, metavar="C", help="scenarios per agent count (default 1)")
    p.add_argument("--seed", type=int, metavar="S", help="seed (default 0)")
    p.add_argument(
        "--horizon", type=int, metavar="T", help="horizon (default: none; switching chooses one)"
    )
    p.add_argument("--moves", type=int, choices=(4, 8), help="grid moves (default 8)")
    p.add_argument("--force", action="store_true", help="replace existing scenario files")
    p.add_argument("--quiet", action="store_true", help="do not list the files written")
    return p


def run(args: argparse.Namespace) -> int:
    from dpcopt.generate import write_family

    spec = {"family": args.family}
    for key in (
        "map",
        "obstacles",
        "communication",
        "separation",
        "count",
        "seed",
        "horizon",
        "moves",
    ):
        if getattr(args, key) is not None:
            spec[key] = getattr(args, key)
    if args.size is not None:
        spec["size"] = list(args.size)
    if args.agents is not None:
        spec["agents"] = list(args.agents)
    paths = write_family(spec, args.out, force=args.force)
    if not args.quiet:
        for p in paths:
            print(p)
        print(f"{len(paths)} {args.family} scenarios in {args.out}", file=sys.stderr)
    return 0
