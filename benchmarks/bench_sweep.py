"""Benchmarks of the Dask sweep engine. Not timed tests: numbers to report.

    python benchmarks/bench_sweep.py speedup    # 40 DPC tasks: serial vs --workers 2, back to back
    python benchmarks/bench_sweep.py overhead   # 200 tiny tasks: the engine's cost per task
    python benchmarks/bench_sweep.py full       # 200 MovingAI tasks, then the report's headline

Serial means the same tasks, run one after another in this process by the
same task code (:func:`dpcopt.bench.tasks.run_task`, one forked child each),
with no Dask. The parallel run includes starting and stopping the local
cluster. The machine may be shared: the load average is printed with each number.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

if "--same-threads" in sys.argv:
    # The serial baseline with the workers' pinning (one BLAS/OpenMP thread): set before numpy loads.
    for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[_k] = "1"
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from dpcopt.bench.results import read_results  # noqa: E402
from dpcopt.bench.runner import run_suite  # noqa: E402
from dpcopt.bench.suite import load_suite  # noqa: E402
from dpcopt.bench.tasks import run_task  # noqa: E402

SUITES = HERE / "suites"


def _load() -> str:
    return "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def _serial(tasks) -> tuple[float, list[dict]]:
    start = time.perf_counter()
    rows = [run_task(t) for t in tasks]
    return time.perf_counter() - start, rows


def speedup(workers: int = 2) -> None:
    suite = load_suite(SUITES / "speedup-dpc-40.yaml")
    tasks = suite.tasks()
    print(f"{len(tasks)} tasks; {_load()}")
    serial, rows = _serial(tasks)
    times = sorted(r["wall_time"] for r in rows)
    print(
        f"serial: {serial:.1f} s (task wall time median {times[len(times) // 2]:.2f} s,"
        f" min {times[0]:.2f}, max {times[-1]:.2f}); {_load()}"
    )
    with tempfile.TemporaryDirectory() as out:
        s = run_suite(suite, out, workers=workers, quiet=True)
        df = read_results(out)
    ptimes = sorted(df["wall_time"])
    print(
        f"--workers {workers}: {s.wall_time:.1f} s, {len(df)} rows, {s.failures} failures"
        f" (task wall time median {ptimes[len(ptimes) // 2]:.2f} s); {_load()}"
    )
    print(f"ratio parallel / serial = {s.wall_time / serial:.2f} (target <= 0.6)")
    cpu_serial = sum(r["cpu_time"] for r in rows)
    print(
        f"CPU seconds of the tasks: serial {cpu_serial:.1f}, parallel {df['cpu_time'].sum():.1f}"
        f" (parallel wall x 2 = {2 * s.wall_time:.1f} core-seconds available)"
    )
    same = sorted(r["status"] for r in rows) == sorted(df["status"])
    print(f"statuses identical serial vs parallel: {same}")


def overhead(workers: int = 2) -> None:
    suite = load_suite(SUITES / "overhead-200.yaml")
    tasks = suite.tasks()
    print(f"{len(tasks)} tasks; {_load()}")
    serial, rows = _serial(tasks)
    own = sum(r["wall_time"] for r in rows)
    print(
        f"serial, no Dask: {serial:.2f} s = {1000 * serial / len(tasks):.1f} ms per task"
        f" ({1000 * own / len(tasks):.1f} ms of it inside the task's own clock)"
    )
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        run_suite(suite, out, workers=workers, quiet=True)
        wall = time.perf_counter() - start
        df = read_results(out)
    busy = df["wall_time"].sum()
    print(
        f"--workers {workers}: {wall:.2f} s for {len(df)} rows (cluster start and stop included); {_load()}"
    )
    print(
        f"engine overhead per task = (wall x workers - task time) / tasks ="
        f" {1000 * (wall * workers - busy) / len(df):.1f} ms"
    )
    per = (wall - _startup(workers)) / len(df)
    print(f"throughput after cluster start-up: {1000 * per:.1f} ms per task")


def _startup(workers: int) -> float:
    import logging

    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as c,
        Client(c),
    ):
        pass
    took = time.perf_counter() - start
    print(f"(an empty local cluster of {workers} starts and stops in {took:.2f} s)")
    return took


def full(workers: int = 2, out: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from dpcopt.report import write_report

    suite = load_suite(SUITES / "movingai-200.yaml")
    out = out or tempfile.mkdtemp(prefix="dpcopt-movingai-200-")
    print(f"{len(suite.tasks())} tasks -> {out}; {_load()}")
    s = run_suite(suite, out, workers=workers, quiet=False)
    print(f"sweep: {s.wall_time:.1f} s, {s.ran} run, {s.failures} error/timeout; {_load()}")
    start = time.perf_counter()
    tables = write_report(out, Path(out) / "report")
    print(f"report: {time.perf_counter() - start:.1f} s -> {Path(out) / 'report' / 'report.md'}")
    print(tables["headline"].to_string(float_format=lambda v: f"{v:.4g}"))
    print(tables["per_map"].to_string(float_format=lambda v: f"{v:.4g}"))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("part", choices=("speedup", "overhead", "full"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="full: the sweep folder (kept)")
    ap.add_argument(
        "--same-threads",
        action="store_true",
        help="pin this process's BLAS/OpenMP threads to 1, as in the workers",
    )
    a = ap.parse_args()
    if a.part == "speedup":
        speedup(a.workers)
    elif a.part == "overhead":
        overhead(a.workers)
    else:
        full(a.workers, a.out)
