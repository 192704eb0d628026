"""The sweep survives a killed worker and Ctrl-C, and a remote cluster gives the rows a local one does.

Real Dask processes, no mocks: `python -m dpcopt bench` subprocesses, worker
processes found with psutil and killed with os.kill, a `dask scheduler` and
`dask worker` started on 127.0.0.1.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time

import pandas as pd
import psutil
import pytest
import yaml
from bench_support import (
    PYTHON,
    REPO,
    bench,
    env,
    wait_rows,
    write_fake_suite,
    write_generated_suite,
)

from dpcopt.bench.suite import load_suite


def _rows(out) -> pd.DataFrame:
    return pd.read_parquet(out / "results")


def _worker_processes(pid: int) -> list[psutil.Process]:
    """The Dask worker processes a local cluster spawned (multiprocessing spawn children)."""
    kids = psutil.Process(pid).children(recursive=False)
    return [p for p in kids if "spawn_main" in " ".join(p.cmdline())]


def _one_row_per_task(suite_path, out) -> pd.DataFrame:
    df = _rows(out)
    keys = {t.key for t in load_suite(suite_path).tasks()}
    assert sorted(df["task"]) == sorted(keys)  # every task exactly once
    assert not df.duplicated(["scenario", "method", "seed"]).any()
    return df


def test_killed_worker_every_task_still_has_one_row(tmp_path):
    suite = write_fake_suite(tmp_path, tasks=8, pause=0.6)
    out = tmp_path / "out"
    proc = bench(str(suite), "--out", str(out), "--workers", "2", "--quiet")
    try:
        wait_rows(out / "results", 2)
        workers = _worker_processes(proc.pid)
        assert len(workers) == 2
        rows_at_kill = len(list((out / "results").glob("*.parquet")))
        os.kill(workers[0].pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert rows_at_kill < 8  # the kill happened mid-sweep
    df = _one_row_per_task(suite, out)
    # The task on the killed worker was retried elsewhere, so every task succeeded.
    assert (df["status"] == "feasible").all(), df[["status", "message"]]
    assert df["valid"].all()


@pytest.mark.slow
def test_sigint_stops_cleanly_and_a_rerun_finishes_every_task_once(tmp_path):
    suite = write_fake_suite(tmp_path, tasks=12, pause=0.8)
    out = tmp_path / "out"
    proc = bench(str(suite), "--out", str(out), "--workers", "2", "--quiet")
    try:
        wait_rows(out / "results", 3)
        family = [p.pid for p in psutil.Process(proc.pid).children(recursive=True)]
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    time.sleep(1.0)
    alive = [
        pid for pid in family if psutil.pid_exists(pid) and psutil.Process(pid).status() != "zombie"
    ]
    assert alive == []  # no orphans
    first = len(_rows(out))
    assert 3 <= first < 12
    rerun = bench(str(suite), "--out", str(out), "--workers", "2", "--quiet")
    _, err = rerun.communicate(timeout=120)
    assert rerun.returncode == 0, err
    df = _one_row_per_task(suite, out)
    assert (df["status"] == "feasible").all()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


COMPARED = [
    "scenario",
    "method",
    "seed",
    "status",
    "cost",
    "lower_bound",
    "horizon",
    "valid",
    "paths",
]


@pytest.mark.slow
def test_remote_scheduler_gives_the_rows_of_a_local_run(tmp_path):
    suite = write_generated_suite(tmp_path, count=2, seeds=[1])
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [PYTHON, "-m", "distributed.cli.dask_scheduler"]
    sched = subprocess.Popen(
        [*dask, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        env=env(),
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    worker = subprocess.Popen(
        [
            PYTHON,
            "-m",
            "distributed.cli.dask_worker",
            address,
            "--nworkers",
            "1",
            "--nthreads",
            "1",
            "--no-dashboard",
        ],
        env={**env(), "OMP_NUM_THREADS": "1"},
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        remote = bench(
            str(suite), "--out", str(tmp_path / "remote"), "--scheduler", address, "--quiet"
        )
        _, err = remote.communicate(timeout=180)
        assert remote.returncode == 0, err
    finally:
        for p in (worker, sched):
            p.terminate()
        for p in (worker, sched):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    local = bench(str(suite), "--out", str(tmp_path / "local"), "--workers", "2", "--quiet")
    _, err = local.communicate(timeout=180)
    assert local.returncode == 0, err
    a = (
        _rows(tmp_path / "remote")
        .sort_values(["scenario", "method", "seed"])
        .reset_index(drop=True)
    )
    b = _rows(tmp_path / "local").sort_values(["scenario", "method", "seed"]).reset_index(drop=True)
    assert len(a) == len(load_suite(suite).tasks())
    pd.testing.assert_frame_equal(a[COMPARED], b[COMPARED])
    assert set(a["worker"]) != set(b["worker"])  # they did run on different clusters


KILLER = "import os, psutil, signal; os.kill(psutil.Process(os.getppid()).ppid(), signal.SIGKILL)"


@pytest.mark.slow
def test_a_task_that_kills_its_worker_is_an_error_row_and_the_sweep_goes_on(tmp_path):
    suite = write_fake_suite(tmp_path, tasks=3, pause=0.2)
    data = yaml.safe_load(suite.read_text())
    (tmp_path / "killer.py").write_text(KILLER)
    # The binary kills the worker process running its task (the parent of the task's child),
    # as an out-of-memory kill would: the retry dies the same way, and the task becomes a row.
    data["methods"].append(
        {
            "method": "external",
            "label": "killer",
            "options": {"command": f"{PYTHON} {tmp_path / 'killer.py'}"},
        }
    )
    suite.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    proc = bench(str(suite), "--out", str(out), "--workers", "2", "--quiet")
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err
    df = _one_row_per_task(suite, out)
    killed = df[df["method"] == "killer"]
    assert (killed["status"] == "error").all() and killed["message"].str.contains(
        "worker died"
    ).all()
    # A task queued on a dying worker may die with it (a killed worker takes its queue along):
    # an error row too, never a missing one.
    fake = df[df["method"] == "fake"]
    assert fake["status"].isin(["feasible", "error"]).all() and (fake["status"] == "feasible").any()
