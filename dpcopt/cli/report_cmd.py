"""``dpcopt report DIR [--out REPORT] [--baseline METHOD]``: the report of a sweep.

Writes ``report.md``, ``report.html`` and PNG figures (success rate, gaps to
the virtual best bound, runtime, performance profiles) into REPORT (default
``DIR/report``). Exit 2 when DIR has no results or METHOD is not in them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dpcopt.errors import InputError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "report",
        help="write the report of a benchmark sweep",
        description="Read DIR/results (written by dpcopt bench) and write report.md, report.html"
        " and PNG figures. Methods are compared on the scenarios every method ran.",
    )
    p.add_argument("sweep", metavar="DIR", help="the --out folder of dpcopt bench")
    p.add_argument(
        "--out", metavar="REPORT", default=None, help="report folder (default DIR/report)"
    )
    p.add_argument(
        "--baseline",
        metavar="METHOD",
        default=None,
        help="add ratios of cost and time to this method label",
    )
    p.add_argument("--force", action="store_true", help="replace an existing report")
    p.add_argument("--quiet", action="store_true", help="do not print the headline table")
    return p


def run(args: argparse.Namespace) -> int:
    from dpcopt.cli.figures import use_file_backend
    from dpcopt.report import FIGURES, write_report

    use_file_backend()  # files only; the CLI is the one place that picks a backend

    sweep = Path(args.sweep)
    if not (sweep / "results").is_dir():
        raise InputError(
            "no results folder here (expected DIR/results from dpcopt bench)",
            key="DIR",
            value=args.sweep,
        )
    out = Path(args.out) if args.out else sweep / "report"
    if out.exists() and not out.is_dir():
        raise InputError("is a file, expected a folder", key="--out", value=str(out))
    written = [out / name for name in ("report.md", "report.html", *FIGURES)]
    existing = [p for p in written if p.exists()]
    if existing and not args.force:
        raise InputError(
            "the report exists; not overwriting it (pass --force to replace it)",
            key="--out",
            value=str(existing[0]),
        )
    tables = write_report(sweep, out, baseline=args.baseline)
    if not args.quiet:
        print(tables["headline"].to_string(float_format=lambda v: f"{v:.4g}"))
        print(f"report: {out / 'report.md'}, {out / 'report.html'}", file=sys.stderr)
    return 0
