"""Run a suite's missing tasks on Dask distributed and write each row as it finishes.

- One Dask task per (scenario, method label, seed), submitted with the task's
  key as its Dask key (``pure=False`` semantics are not needed: keys are unique).
- Without ``scheduler`` a :class:`distributed.LocalCluster` starts with
  ``workers`` processes of one thread each; BLAS/OpenMP threads are pinned to 1
  in the workers' environment before they import numpy (the nanny's
  ``pre-spawn-environ``), so workers do not fight over the cores. HiGHS runs
  single-threaded unless told otherwise.
- ``distributed.scheduler.allowed-failures`` is 1 on the local cluster: a task
  whose worker dies is retried once on another worker (a node lost by bad luck),
  and if it kills that one too it becomes an ``error`` row (out of memory...).
- Rows are written by the client as futures complete (``as_completed``), so a
  crash or Ctrl-C loses nothing that finished, and a rerun skips every task
  that has a row. Client and cluster are closed in ``finally``.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from dpcopt.bench.results import done_keys, write_row
from dpcopt.bench.suite import Suite, Task
from dpcopt.bench.tasks import row_for_failure, run_task

__all__ = ["SweepSummary", "run_suite", "WORKER_ENV"]

WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
FAILED = ("error", "timeout")


@dataclass(frozen=True)
class SweepSummary:
    """What :func:`run_suite` did.

    Attributes
    ----------
    total : int
        Tasks in the suite.
    skipped : int
        Tasks that already had a row (not run again).
    ran : int
        Tasks that finished in this run (a row was written).
    failures : int
        Rows of this run with status ``error`` or ``timeout``.
    wall_time : float
        Seconds this run took (0 when there was nothing to run).

    Examples
    --------
    >>> s = SweepSummary(total=6, skipped=2, ran=4, failures=1, wall_time=3.5)
    >>> s.total - s.skipped == s.ran
    True
    """

    total: int  # tasks in the suite
    skipped: int  # already had a row
    ran: int  # finished in this run
    failures: int  # rows with status error or timeout in this run
    wall_time: float


def run_suite(
    suite: Suite,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
) -> SweepSummary:
    """Run every task of ``suite`` without a row in ``out_dir/results``.

    Parameters
    ----------
    suite : Suite
        The checked suite (:func:`dpcopt.bench.load_suite`).
    out_dir : path
        The sweep's folder; rows go to ``out_dir/results/<task>.parquet``
        (created if missing). Leftover temporary rows of a crashed run are removed.
    workers : int, optional
        Local worker processes (default: ``os.cpu_count()``); ignored with ``scheduler``.
    scheduler : str, optional
        The address of a running Dask scheduler (``tcp://host:port``).
    quiet : bool
        No progress bar.

    Returns
    -------
    SweepSummary
        The counts of this run; when every task already has a row, no cluster
        starts and ``ran`` and ``wall_time`` are 0.

    Examples
    --------
    >>> import tempfile
    >>> from dpcopt.bench.results import write_row
    >>> from dpcopt.bench.tasks import run_task
    >>> from dpcopt.bench.suite import suite_from_mapping
    >>> suite = suite_from_mapping({"name": "demo", "methods": ["independent"],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> out = tempfile.mkdtemp()
    >>> for task in suite.tasks():  # run here, without Dask
    ...     _ = write_row(f"{out}/results", run_task(task, fork=False))
    >>> run_suite(suite, out, quiet=True)  # every task has its row: nothing starts
    SweepSummary(total=1, skipped=1, ran=0, failures=0, wall_time=0.0)
    """
    import dask
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    results = Path(out_dir) / "results"
    results.mkdir(parents=True, exist_ok=True)
    for stale in results.glob(".*.tmp"):  # a row cut short by a crash
        stale.unlink(missing_ok=True)
    tasks = suite.tasks()
    done = done_keys(results)
    todo = [t for t in tasks if t.key not in done]
    start = time.perf_counter()
    if not todo:
        return SweepSummary(len(tasks), len(tasks) - len(todo), 0, 0, 0.0)
    cluster = client = None
    ran = failures = 0
    config = {
        "distributed.scheduler.allowed-failures": 1,
        "distributed.nanny.pre-spawn-environ": WORKER_ENV,
        "distributed.admin.tick.limit": "1h",  # a long solve holding the GIL is not a fault
    }
    bar = tqdm(total=len(todo), disable=quiet, file=sys.stderr, unit="task", desc=suite.name)
    try:
        with dask.config.set(config):
            if scheduler:
                client = Client(scheduler, timeout="30s")
            else:
                n = workers or os.cpu_count() or 1
                cluster = LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    env=WORKER_ENV,
                )
                client = Client(cluster)
            by_key = {t.key: t for t in todo}
            futures = [client.submit(run_task, t, key=f"dpcopt-{t.key}", pure=False) for t in todo]
            for fut in as_completed(futures):
                task = by_key[fut.key.removeprefix("dpcopt-")]
                row = _row(fut, task)
                write_row(results, row)
                fut.release()
                ran += 1
                failures += row["status"] in FAILED
                bar.set_postfix(failures=failures, refresh=False)
                bar.update(1)
    finally:
        bar.close()
        _close(client, cluster)
    return SweepSummary(
        len(tasks), len(tasks) - len(todo), ran, failures, time.perf_counter() - start
    )


def _row(fut, task: Task) -> dict:
    from distributed.scheduler import KilledWorker

    try:
        return fut.result()
    except KilledWorker as exc:
        return row_for_failure(
            task, "error", f"its worker died twice while running it (out of memory?): {exc}"
        )
    except Exception as exc:  # lost, cancelled, or a fault outside the task's own code
        return row_for_failure(task, "error", f"{type(exc).__name__}: {exc}")


def _close(client, cluster) -> None:
    for thing in (client, cluster):
        if thing is None:
            continue
        try:
            thing.close()
        except Exception:  # closing after Ctrl-C or a lost scheduler: nothing more to do
            pass


def pending(tasks: Iterable[Task], out_dir: str | Path) -> list[Task]:
    """The tasks without a row yet."""
    done = done_keys(Path(out_dir) / "results")
    return [t for t in tasks if t.key not in done]
