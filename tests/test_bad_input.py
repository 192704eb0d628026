"""Every kind of bad input: exit code 2, one line on stderr naming file, key, value; no traceback."""

from __future__ import annotations

import pytest

from dpcopt.cli import main

OK_AGENTS = "agents:\n  - {name: a, start: [0, 0], goal: [3, 0]}\n  - {name: b, start: [0, 2], goal: [3, 2]}\n"
MAP = "map: {size: [4, 3]}\n"

CASES = {
    # name: (file name, text, expected key fragment, expected value fragment)
    "yaml-syntax": ("s.yaml", "map: {size: [4, 3]\nagents: [", "line", None),
    "json-syntax": ("s.json", '{"map": {"size": [4, 3]}, "agents": [}', "line", None),
    "unknown-key": ("s.yaml", MAP + OK_AGENTS + "colour: red\n", "colour", "red"),
    "unknown-nested-key": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {separaton: 1}\n",
        "constraints.separaton",
        "1",
    ),
    "missing-map": ("s.yaml", OK_AGENTS, "map", "missing"),
    "missing-agents": ("s.yaml", MAP, "agents", "missing"),
    "missing-goal": (
        "s.yaml",
        MAP + "agents: [{name: a, start: [0, 0]}]\n",
        "agents[0].goal",
        "missing",
    ),
    "wrong-type-moves": ("s.yaml", MAP + OK_AGENTS + "moves: eight\n", "moves", "eight"),
    "bad-moves": ("s.yaml", MAP + OK_AGENTS + "moves: 6\n", "moves", "6"),
    "wrong-type-cell": (
        "s.yaml",
        MAP + "agents: [{name: a, start: [0, x], goal: [1, 1]}]\n",
        "agents[0].start",
        "x",
    ),
    "bad-cost": ("s.yaml", MAP + OK_AGENTS + "cost: money\n", "cost", "money"),
    "start-off-map": (
        "s.yaml",
        MAP + "agents: [{name: a, start: [4, 0], goal: [1, 1]}]\n",
        "agents[0].start",
        "[4, 0]",
    ),
    "goal-off-map": (
        "s.yaml",
        MAP + "agents: [{name: a, start: [0, 0], goal: [1, -1]}]\n",
        "agents[0].goal",
        "[1, -1]",
    ),
    "goal-blocked": (
        "s.yaml",
        'map: {rows: ["..@", "..."]}\nagents: [{name: a, start: [0, 0], goal: [2, 0]}]\n',
        "agents[0].goal",
        "[2, 0]",
    ),
    "start-blocked": (
        "s.yaml",
        'map: {rows: ["@..", "..."]}\nagents: [{name: a, start: [0, 0], goal: [2, 0]}]\n',
        "agents[0].start",
        "[0, 0]",
    ),
    "shared-start": (
        "s.yaml",
        MAP
        + "agents:\n  - {name: a, start: [0, 0], goal: [3, 0]}\n  - {name: b, start: [0, 0], goal: [3, 2]}\n",
        "agents[1].start",
        "[0, 0]",
    ),
    "shared-goal": (
        "s.yaml",
        MAP
        + "agents:\n  - {name: a, start: [0, 0], goal: [3, 0]}\n  - {name: b, start: [1, 0], goal: [3, 0]}\n",
        "agents[1].goal",
        "[3, 0]",
    ),
    "duplicate-names": (
        "s.yaml",
        MAP
        + "agents:\n  - {name: a, start: [0, 0], goal: [3, 0]}\n  - {name: a, start: [1, 0], goal: [3, 1]}\n",
        "agents[1].name",
        "a",
    ),
    "unknown-agent-in-pair": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {communication: {distance: 3, pairs: [[a, zed]]}}\n",
        "constraints.communication.pairs",
        "zed",
    ),
    "negative-separation": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {separation: -1}\n",
        "constraints.separation",
        "-1",
    ),
    "nan-separation": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {separation: .nan}\n",
        "constraints.separation",
        "nan",
    ),
    "negative-distance": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {communication: {distance: -2, pairs: all}}\n",
        "constraints.communication.distance",
        "-2",
    ),
    "nan-distance": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {communication: {distance: .nan, pairs: all}}\n",
        "constraints.communication.distance",
        "nan",
    ),
    "zero-distance": (
        "s.yaml",
        MAP + OK_AGENTS + "constraints: {communication: {distance: 0, pairs: all}}\n",
        "constraints.communication.distance",
        "0",
    ),
    "distance-below-separation": (
        "s.yaml",
        MAP
        + OK_AGENTS
        + "constraints: {separation: 2, communication: {distance: 1.5, pairs: all}}\n",
        "constraints.communication.distance",
        "1.5",
    ),
    "schedule-overlap": (
        "s.yaml",
        MAP + OK_AGENTS + "horizon: 6\nconstraints: {communication: {distance: 3, schedule: ["
        "{from: 0, to: 3, pairs: [[a, b]]}, {from: 3, to: 6, pairs: [[a, b]]}]}}\n",
        "schedule[1].from",
        "3",
    ),
    "schedule-gap": (
        "s.yaml",
        MAP + OK_AGENTS + "horizon: 6\nconstraints: {communication: {distance: 3, schedule: ["
        "{from: 0, to: 2, pairs: [[a, b]]}, {from: 4, to: 6, pairs: [[a, b]]}]}}\n",
        "schedule[1].from",
        "4",
    ),
    "schedule-not-from-zero": (
        "s.yaml",
        MAP + OK_AGENTS + "horizon: 6\nconstraints: {communication: {distance: 3, schedule: ["
        "{from: 1, to: 6, pairs: [[a, b]]}]}}\n",
        "schedule[0].from",
        "1",
    ),
    "schedule-outside-horizon": (
        "s.yaml",
        MAP + OK_AGENTS + "horizon: 6\nconstraints: {communication: {distance: 3, schedule: ["
        "{from: 0, to: 9, pairs: [[a, b]]}]}}\n",
        "schedule[0].to",
        "9",
    ),
    "schedule-short-of-horizon": (
        "s.yaml",
        MAP + OK_AGENTS + "horizon: 6\nconstraints: {communication: {distance: 3, schedule: ["
        "{from: 0, to: 4, pairs: [[a, b]]}]}}\n",
        "schedule",
        "4",
    ),
    "negative-horizon": ("s.yaml", MAP + OK_AGENTS + "horizon: -3\n", "horizon", "-3"),
    "horizon-not-integer": ("s.yaml", MAP + OK_AGENTS + "horizon: 2.5\n", "horizon", "2.5"),
    "no-agents": ("s.yaml", MAP + "agents: []\n", "agents", "[]"),
    "two-map-kinds": ("s.yaml", "map: {size: [4, 3], rows: ['....']}\n" + OK_AGENTS, "map", "rows"),
    "map-short-row": ("s.yaml", 'map: {rows: ["....", "..."]}\n' + OK_AGENTS, "map.rows", "..."),
    "map-unknown-char": (
        "s.yaml",
        'map: {rows: ["....", "..x.", "...."]}\n' + OK_AGENTS,
        "map.rows",
        "..x.",
    ),
    "map-file-not-found": (
        "s.yaml",
        "map: {file: nowhere.map}\n" + OK_AGENTS,
        "map.file",
        "nowhere.map",
    ),
}


def _run(args, capsys):
    code = main(args)
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scenario_exits_2_with_one_line(case, write, capsys):
    name, text, key, value = CASES[case]
    path = write(name, text)
    code, err = _run(["solve", str(path), "--method", "independent"], capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert str(path) in lines[0] or path.name in lines[0]
    assert key in lines[0]
    if value is not None:
        assert value in lines[0]


def test_file_not_found(tmp_path, capsys):
    code, err = _run(["solve", str(tmp_path / "missing.yaml")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "missing.yaml" in err and "not found" in err


MAP_FILES = {
    "bad-header": "type octile\nheigth 2\nwidth 3\nmap\n...\n...\n",
    "short-rows": "type octile\nheight 2\nwidth 3\nmap\n...\n..\n",
    "missing-rows": "type octile\nheight 3\nwidth 3\nmap\n...\n...\n",
    "unknown-chars": "type octile\nheight 2\nwidth 3\nmap\n...\n.#.\n",
}


@pytest.mark.parametrize("case", sorted(MAP_FILES))
def test_malformed_map_file(case, write, capsys):
    write("m.map", MAP_FILES[case])
    path = write("s.yaml", "map: {file: m.map}\nagents: [{name: a, start: [0, 0], goal: [2, 0]}]\n")
    code, err = _run(["solve", str(path), "--method", "independent"], capsys)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "m.map" in err and "line" in err


def test_scen_with_fewer_rows_than_count(write, capsys):
    write("m.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    write("m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t2.4\n")
    path = write("s.yaml", "map: {file: m.map}\nagents: {scen: m.scen, count: 2}\n")
    code, err = _run(["solve", str(path), "--method", "independent"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "agents.count" in err and "2" in err


def test_scen_agent_on_blocked_cell(write, capsys):
    write("m.map", "type octile\nheight 2\nwidth 3\nmap\n..@\n...\n")
    write("m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\t2\n")
    path = write("s.yaml", "map: {file: m.map}\nagents: {scen: m.scen, count: 1}\n")
    code, err = _run(["solve", str(path), "--method", "independent"], capsys)
    assert code == 2 and "agents[0].goal" in err and "blocked" in err


def test_unknown_method_and_option(write, capsys):
    path = write("s.yaml", MAP + OK_AGENTS)
    code, err = _run(["solve", str(path), "--method", "magic"], capsys)
    assert code == 2 and "method" in err and "magic" in err and "independent" in err
    code, err = _run(["solve", str(path), "--method", "independent", "-o", "colour=red"], capsys)
    assert code == 2 and "colour" in err and "time_limit" in err


def test_output_never_overwrites(write, capsys):
    path = write("s.yaml", MAP + OK_AGENTS)
    plan = write("plan.json", "my own notes\n")
    code, err = _run(["solve", str(path), "--method", "independent", "--out", str(plan)], capsys)
    assert code == 2 and "--out" in err and "exists" in err
    assert plan.read_text() == "my own notes\n"
    as_json = write(
        "s.json",
        '{"map": {"size": [4, 3]}, "agents": [{"name": "a", "start": [0, 0], "goal": [3, 0]}]}',
    )
    code, err = _run(
        ["solve", str(as_json), "--method", "independent", "--out", str(as_json), "--force"], capsys
    )
    assert code == 2 and "input" in err
    assert "agents" in as_json.read_text()
    code, err = _run(["solve", str(path), "--method", "independent", "--plot", "mine"], capsys)
    assert code == 2 and ".png" in err  # no suffix: matplotlib would write mine.png unchecked


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        (
            'map: {rows: [".@.", ".@.", ".@."]}\nagents: [{name: a, start: [0, 0], goal: [2, 2]}]\n',
            "unreachable",
        ),
        (MAP + "horizon: 2\nagents: [{name: a, start: [0, 0], goal: [3, 0]}]\n", "too short"),
    ],
)
def test_unsolvable_is_infeasible_not_bad_input(text, reason, write, capsys):
    import json

    path = write("s.yaml", text)
    code = main(["solve", str(path), "--method", "independent", "--json"])
    out = capsys.readouterr().out
    assert code == 1
    result = json.loads(out)
    assert result["status"] == "infeasible" and reason in result["message"]
    assert result["paths"] is None and result["cost"] is None
