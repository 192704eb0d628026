"""Run one task where it lands (a Dask worker, or this process): solve, validate, measure.

The solve runs in a forked child of the worker process, for three reasons:
the hard limit (a method that ignores its ``time_limit`` is killed at
``hard_limit`` and the row says ``timeout``, while the worker lives on); memory
(a child that runs out of memory dies alone, and the row says ``error``); and
the peak resident memory of *this* task (``ru_maxrss`` of a long-lived worker
only ever grows). The worker imports the method before forking, so the child
starts warm. Without ``fork`` (not Linux/macOS) the task runs in-process, with
the method's own time limit only.
"""

from __future__ import annotations

import json
import os
import pickle
import resource
import select
import signal
import sys
import time
import traceback
from datetime import datetime, timezone
from typing import Any

from dpcopt.bench._proc import die_with_parent
from dpcopt.bench.suite import Task

__all__ = ["run_task", "row_for_failure"]

_MB = (
    1024.0 if sys.platform != "darwin" else 1024.0 * 1024.0
)  # ru_maxrss units: KiB, bytes on macOS


def _version() -> str:
    from dpcopt import __version__

    return __version__


def _base_row(task: Task, worker: str, started_at: str) -> dict[str, Any]:
    return {
        "suite": task.suite,
        "scenario": task.scenario.id,
        "map": task.scenario.map,
        "agents": task.scenario.agents,
        "method": task.method.label,
        "options": json.dumps(dict(task.method.options), sort_keys=True, default=str),
        "seed": task.seed,
        "cost": None,
        "lower_bound": None,
        "gap": None,
        "solve_time": None,
        "wall_time": None,
        "peak_memory_mb": None,
        "cpu_time": None,
        "horizon": None,
        "valid": None,
        "paths": None,
        "message": "",
        "worker": worker,
        "dpcopt_version": _version(),
        "started_at": started_at,
        "task": task.key,
    }


def row_for_failure(task: Task, status: str, message: str, *, worker: str = "") -> dict[str, Any]:
    """The row of a task that never returned (its worker died, it was lost).

    Parameters
    ----------
    task : Task
        The task whose row it is.
    status : str
        The row's status (the runner uses ``error``).
    message : str
        Why; whitespace is collapsed and the text cut at 2000 characters.
    worker : str
        The worker's address, if known.

    Returns
    -------
    dict
        A complete row (every column of :data:`dpcopt.bench.results.COLUMNS`),
        its results (cost, times, paths...) None.

    Examples
    --------
    >>> from dpcopt.bench.suite import suite_from_mapping
    >>> suite = suite_from_mapping({"name": "demo", "methods": ["independent"],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> row = row_for_failure(suite.tasks()[0], "error", "its worker died\\n twice")
    >>> row["status"], row["message"], row["cost"], row["method"]
    ('error', 'its worker died twice', None, 'independent')
    """
    row = _base_row(task, worker, datetime.now(timezone.utc).isoformat(timespec="milliseconds"))
    row.update(status=status, message=" ".join(message.split())[:2000])
    return row


def _where() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"local:{os.getpid()}"


def _solve(task: Task) -> dict[str, Any]:
    """The part that runs in the child: rebuild, solve, validate; the row's results."""
    from dpcopt.bench.payload import scenario_from_payload
    from dpcopt.solve import finish, solve

    scenario = scenario_from_payload(dict(task.scenario.payload), label=task.scenario.id)
    options = dict(task.method.options)
    if task.method.seeded:
        options["seed"] = task.seed
    if task.method.method in _peer_names():
        from dpcopt.bench.peers import peer

        func = peer(task.method.method)
        start = time.perf_counter()
        outcome = func(scenario, time_limit=task.time_limit, **options)
        result = finish(scenario, task.method.label, outcome, time.perf_counter() - start)
    else:
        result = solve(scenario, method=task.method.method, time_limit=task.time_limit, **options)
    paths = (
        None
        if result.paths is None
        else json.dumps({k: [list(c) for c in p] for k, p in result.paths.items()})
    )
    return {
        "status": result.status,
        "cost": result.cost,
        "lower_bound": result.lower_bound,
        "gap": result.gap,
        "solve_time": result.solve_time,
        "horizon": result.horizon,
        "valid": None if result.paths is None else not result.violations,
        "paths": paths,
        "message": result.message or "",
    }


def _peer_names() -> tuple[str, ...]:
    from dpcopt.bench.peers import PEERS

    return tuple(PEERS)


def _child_result(task: Task) -> dict[str, Any]:
    try:
        out = _solve(task)
    except Exception as exc:  # a task that raises is a row, not a crash
        tb = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" at {tb[0].filename.rsplit('/', 1)[-1]}:{tb[0].lineno}" if tb else ""
        out = {"status": "error", "message": f"{type(exc).__name__}: {exc}{where}"}
    usage = resource.getrusage(resource.RUSAGE_SELF)
    out["peak_memory_mb"] = usage.ru_maxrss / _MB
    out["cpu_time"] = usage.ru_utime + usage.ru_stime  # a forked child's own (reset at fork)
    return out


def _warm(task: Task) -> None:
    # Import the method (and the validator) in the worker once, so forked children start warm.
    import dpcopt.bench.payload  # noqa: F401
    import dpcopt.validate  # noqa: F401
    from dpcopt.solve import _method

    if task.method.method not in _peer_names():
        _method(task.method.method)


def run_task(task: Task, *, fork: bool | None = None) -> dict[str, Any]:
    """Run ``task`` and return its complete row (SUITE.md columns); never raises for the task's faults.

    Parameters
    ----------
    task : Task
        The task (its scenario travels as a value).
    fork : bool, optional
        Solve in a forked child process, stopped at ``task.hard_limit``
        (default: when ``os.fork`` exists). With False the solve runs in this
        process and only the method's own time limit holds.

    Returns
    -------
    dict
        A value for every column of :data:`dpcopt.bench.results.COLUMNS`. A
        method that raises gives status ``error`` with the exception in
        ``message``; one killed at the hard limit gives ``timeout``. ``valid``
        is the validator's verdict on the plan (None without a plan).

    Examples
    --------
    >>> from dpcopt.bench.suite import suite_from_mapping
    >>> suite = suite_from_mapping({"name": "demo", "methods": ["independent"],
    ...     "scenarios": [{"generate": {"family": "chain", "agents": 2, "size": [6, 6]}}]})
    >>> row = run_task(suite.tasks()[0], fork=False)
    >>> row["scenario"], row["method"], row["agents"], row["wall_time"] > 0
    ('chain-0', 'independent', 2, True)
    """
    started_at = datetime.now(timezone.utc).isoformat(timespec="milliseconds")
    worker = _where()
    row = _base_row(task, worker, started_at)
    try:
        _warm(task)
    except Exception as exc:
        row.update(status="error", message=f"{type(exc).__name__}: {exc}", wall_time=0.0)
        return row
    # The clocks start once the worker has imported the method (a one-off per worker).
    start = time.perf_counter()
    if fork is None:
        fork = hasattr(os, "fork")
    if not fork:
        out = _child_result(task)
    else:
        out = _forked(task, start)
    row.update(out)
    row["wall_time"] = time.perf_counter() - start
    row["message"] = " ".join(str(row.get("message") or "").split())[:2000]
    return row


def _forked(task: Task, start: float) -> dict[str, Any]:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: solve, send the pickled result, leave without cleanup
        code = 0
        try:
            os.close(r)
            os.setpgid(0, 0)  # its own group: a hard stop also ends what it started (a peer binary)
            die_with_parent()
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            data = pickle.dumps(_child_result(task))
            view = memoryview(data)
            while view:
                n = os.write(w, view)
                view = view[n:]
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    os.close(w)
    chunks: list[bytes] = []
    deadline = start + task.hard_limit
    timed_out = False
    try:
        while True:
            left = deadline - time.perf_counter()
            if left <= 0:
                timed_out = True
                break
            ready, _, _ = select.select([r], [], [], min(left, 1.0))
            if ready:
                chunk = os.read(r, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
    finally:
        os.close(r)
        if timed_out:
            _kill(pid)
        _, status = os.waitpid(pid, 0)
    if timed_out:
        return {
            "status": "timeout",
            "message": f"stopped after the hard limit of {task.hard_limit:g} s (time_limit {task.time_limit:g} s)",
        }
    if chunks and os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
        return pickle.loads(b"".join(chunks))
    if os.WIFSIGNALED(status):
        sig = signal.Signals(os.WTERMSIG(status)).name
        hint = " (out of memory?)" if sig == "SIGKILL" else ""
        return {"status": "error", "message": f"the task's process was killed by {sig}{hint}"}
    return {
        "status": "error",
        "message": f"the task's process exited with code {os.WEXITSTATUS(status)}",
    }


def _kill(pid: int) -> None:
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
