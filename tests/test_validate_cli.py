"""``dpcopt validate SCENARIO PLAN.json [--json]``: output and exit codes 0 / 1 / 2."""

from __future__ import annotations

import json

import pytest

from dpcopt.cli import main

SCENARIO = """\
map: {rows: ["....", ".@..", "...."]}
horizon: 3
agents:
  - {name: a, start: [0, 0], goal: [3, 0]}
  - {name: b, start: [0, 2], goal: [3, 2]}
constraints: {separation: 1, communication: {distance: 2.5, pairs: all}}
"""
GOOD = {"a": [[0, 0], [1, 0], [2, 0], [3, 0]], "b": [[0, 2], [1, 2], [2, 2], [3, 2]]}


@pytest.fixture
def files(tmp_path):
    (tmp_path / "s.yaml").write_text(SCENARIO)

    def plan(paths, horizon=3, name="plan.json"):
        p = tmp_path / name
        p.write_text(json.dumps({"status": "feasible", "horizon": horizon, "paths": paths}))
        return str(p)

    return str(tmp_path / "s.yaml"), plan


def test_valid_plan_exits_0_with_its_cost(files, capsys):
    scen, plan = files
    assert main(["validate", scen, plan(GOOD)]) == 0
    out = capsys.readouterr().out
    assert out == "valid plan, cost 6 (distance 6, time 6), horizon 3\n"


def test_invalid_plan_exits_1_with_one_line_per_violation(files, capsys):
    scen, plan = files
    bad = {"a": [[0, 0], [1, 1], [2, 0], [3, 0]], "b": [[0, 2], [1, 2], [2, 2], [3, 2]], "c": []}
    assert main(["validate", scen, plan(bad)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "blocked: a at t=1: cell (1, 1) is blocked"
    assert lines[1:] == [
        "unknown_agent: c: not an agent of the scenario",
        "invalid plan: 2 violations",
    ]


def test_json_output(files, capsys):
    scen, plan = files
    assert main(["validate", scen, plan(GOOD), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got == {
        "valid": True,
        "horizon": 3,
        "cost": 6.0,
        "cost_distance": 6.0,
        "cost_time": 6.0,
        "violations": [],
    }
    far = {"a": GOOD["a"], "b": [[0, 2], [0, 2], [0, 2], [0, 2]]}
    assert main(["validate", scen, plan(far), "--json"]) == 1
    got = json.loads(capsys.readouterr().out)
    assert got["valid"] is False
    assert got["violations"][0] == {
        "kind": "goal",
        "agents": ["b"],
        "step": 3,
        "value": 3.0,
        "bound": 0.0,
    }
    assert {v["kind"] for v in got["violations"]} == {"goal", "communication"}


def test_plan_horizon_mismatch_is_invalid(files, capsys):
    scen, plan = files
    assert main(["validate", scen, plan(GOOD, horizon=4)]) == 1
    out = capsys.readouterr().out
    assert "length: plan: plan horizon 4, scenario horizon 3" in out


@pytest.mark.parametrize(
    ("which", "words"),
    [
        ("scenario", "file not found"),
        ("plan", "file not found"),
        ("syntax", "JSON syntax error"),
        ("null", "no paths"),
    ],
)
def test_bad_input_exits_2_with_one_line_on_stderr(files, tmp_path, capsys, which, words):
    scen, plan = files
    args = [scen, plan(GOOD)]
    if which == "scenario":
        args[0] = str(tmp_path / "missing.yaml")
    elif which == "plan":
        args[1] = str(tmp_path / "missing.json")
    elif which == "syntax":
        (tmp_path / "broken.json").write_text("{")
        args[1] = str(tmp_path / "broken.json")
    else:
        (tmp_path / "null.json").write_text('{"status": "infeasible", "paths": null}')
        args[1] = str(tmp_path / "null.json")
    assert main(["validate", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and words in captured.err
    assert captured.err.startswith("dpcopt validate: ")
