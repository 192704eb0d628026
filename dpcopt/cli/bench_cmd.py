"""``dpcopt bench SUITE --out DIR``: run a benchmark suite on Dask, one Parquet row per task.

Exit codes: 0 every task has a row (whatever its status), 2 bad input (a bad
suite is reported before any task runs), 130 interrupted (finished rows kept;
rerun the same command to resume).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dpcopt.errors import InputError

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "bench",
        help="run a benchmark suite (Dask; resumable)",
        description="Run every (scenario, method, seed) of a suite file as a Dask task and write"
        " one Parquet row per task to DIR/results/. A rerun with the same --out runs only the"
        " tasks without a row.",
    )
    p.add_argument(
        "suite", metavar="SUITE", help="suite file (.yaml, .yml or .json; see docs/bench.md)"
    )
    p.add_argument(
        "--out", required=True, metavar="DIR", help="the sweep's folder (created; reused to resume)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the number of cores)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="check the suite and list the tasks to run; run nothing",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace) -> int:
    from dpcopt.bench.runner import pending, run_suite
    from dpcopt.bench.suite import load_suite

    if args.workers is not None and args.workers < 1:
        raise InputError("expected a number of workers >= 1", key="--workers", value=args.workers)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("is a file, expected a folder", key="--out", value=args.out)
    if out.is_dir() and any(out.iterdir()) and not (out / "results").is_dir():
        raise InputError(
            "the folder holds other files; not writing into it", key="--out", value=args.out
        )
    suite = load_suite(args.suite)
    tasks = suite.tasks()
    if args.dry_run:
        todo = pending(tasks, out)
        for t in todo:
            print(f"{t.scenario.id}\t{t.method.label}\t{t.seed}\t{t.key}")
        print(f"{len(todo)} of {len(tasks)} tasks to run", file=sys.stderr)
        return 0
    summary = run_suite(
        suite, out, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet
    )
    if not args.quiet:
        print(
            f"{suite.name}: {summary.ran} tasks run ({summary.failures} error or timeout),"
            f" {summary.skipped} already done, {summary.total} in all; {summary.wall_time:.1f} s;"
            f" results in {out / 'results'}",
            file=sys.stderr,
        )
    return 0
