"""Peers as method labels: pymapf's CBS and an external binary; the hard limit and failures as rows."""

from __future__ import annotations

import psutil
import pytest
import yaml
from bench_support import FAKE_SOLVER, MAPF_SCENARIO, PYTHON
from conftest import movingai_or_skip

from dpcopt.bench.peers import parse_paths_file
from dpcopt.bench.suite import load_suite
from dpcopt.bench.tasks import run_task


def _suite(tmp_path, methods, *, scenario=None, **over):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scenario or MAPF_SCENARIO))
    data = {
        "name": "peers",
        "time_limit": 5,
        "scenarios": [{"files": ["s.yaml"]}],
        "methods": methods,
        **over,
    }
    (tmp_path / "suite.yaml").write_text(yaml.safe_dump(data))
    return load_suite(tmp_path / "suite.yaml")


def test_external_binary_rows_are_validated(tmp_path):
    (tmp_path / "fake.py").write_text(FAKE_SOLVER)
    cmd = f"{PYTHON} {tmp_path / 'fake.py'} {{scen}} {{output}} 0"
    suite = _suite(tmp_path, [{"method": "external", "label": "fake", "options": {"command": cmd}}])
    (row,) = [run_task(t) for t in suite.tasks()]
    assert (row["status"], row["valid"], row["cost"], row["horizon"]) == ("feasible", True, 3.0, 1)


def test_a_task_past_its_hard_limit_is_a_timeout_row(tmp_path):
    suite = _suite(
        tmp_path,
        [{"method": "external", "options": {"command": "sleep 61.25"}}],
        time_limit=1,
        hard_limit=1.5,
    )
    (row,) = [run_task(t) for t in suite.tasks()]
    assert row["status"] == "timeout" and "hard limit" in row["message"]
    assert 1.5 <= row["wall_time"] < 10
    # The binary the task started was stopped with it.
    left = [p for p in psutil.process_iter(["cmdline"]) if p.info["cmdline"] == ["sleep", "61.25"]]
    assert left == []


def test_a_task_that_raises_is_an_error_row(tmp_path):
    # A plan as an option needs the scenario: the suite cannot check it when it loads
    # (a bad value of any other option is bad input there), so the task raises.
    suite = _suite(tmp_path, [{"method": "qp", "options": {"start": [[[0, 0], [9, 9]]]}}])
    (row,) = [run_task(t) for t in suite.tasks()]
    assert row["status"] == "error" and "start" in row["message"] and row["cost"] is None


def test_cbs_peer_matches_the_reference_optimum(tmp_path):
    pytest.importorskip("pymapf", reason="pymapf (the bench extra) is not installed")
    m = movingai_or_skip()
    entry = {
        "movingai": {
            "map": str(m / "maps" / "empty-8-8.map"),
            "scens": [str(m / "scens" / "empty-8-8-random-1.scen")],
            "counts": [8],
        }
    }
    data = {"name": "cbs", "time_limit": 60, "scenarios": [entry], "methods": ["cbs"]}
    (tmp_path / "suite.yaml").write_text(yaml.safe_dump(data))
    (row,) = [run_task(t) for t in load_suite(tmp_path / "suite.yaml").tasks()]
    # shared/benchmarks/README.md: empty-8-8-random-1, 8 agents, optimal sum of costs 45.
    assert (row["status"], row["valid"], row["cost"]) == ("optimal", True, 45.0)


def test_output_parsers_agree_on_the_same_plan():
    lacam = "agents=2\nsolution=\n0:(1,2),(3,0),\n1:(1,3),(3,1),\n2:(2,3),(3,1),\n"
    eecbs = "Agent 0: (2,1)->(3,1)->(3,2)->\nAgent 1: (0,3)->(1,3)->\n"
    assert parse_paths_file(lacam, "lacam", 2) == [
        [(1, 2), (1, 3), (2, 3)],
        [(3, 0), (3, 1), (3, 1)],
    ]
    assert parse_paths_file(eecbs, "eecbs", 2) == [[(1, 2), (1, 3), (2, 3)], [(3, 0), (3, 1)]]
    assert parse_paths_file("no plan", "lacam", 2) is None
