"""``dpcopt.control.analyze_scenario``: the report ``dpcopt stability SCENARIO`` prints, from Python.

Every topology form of a ``control:`` section (fixed, range, schedule) and
the scenario's own communication pairs; the CLI's JSON is the oracle.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from dpcopt.cli import main
from dpcopt.control import analyze_scenario, config_from_scenario
from dpcopt.control.stability import scenario_loop
from dpcopt.formation import SwitchingStabilityReport, SwitchingTopology, Topology, analyze
from dpcopt.loading import load_scenario
from dpcopt.plan_io import read_plan

AGENTS = (
    "map: {size: [8, 8]}\n"
    "agents:\n"
    "  - {name: a, start: [0, 0], goal: [0, 0]}\n"
    "  - {name: b, start: [3, 0], goal: [3, 0]}\n"
    "  - {name: c, start: [3, 3], goal: [3, 3]}\n"
    "  - {name: d, start: [0, 3], goal: [0, 3]}\n"
)
FORMS = {
    "edges": "control:\n  leader: a\n  gamma: 0.6\n"
    "  topology: {edges: [[a, b], [b, c], [c, d], [d, a]]}\n",
    "range": "control:\n  topology: {range: 3.5}\n",
    "schedule": "control:\n  topology:\n    schedule:\n"
    "      - {from: 0, to: 5, edges: [[b, a], [c, a], [d, a]]}\n"
    "      - {from: 6, to: 9, edges: [[b, a], [c, b]]}\n",
    "pairs": "constraints:\n  communication: {distance: 5, pairs: [[a, b], [b, c], [c, d]]}\n",
    "comm-schedule": "horizon: 9\nconstraints:\n  communication:\n    distance: 5\n"
    "    schedule:\n      - {from: 0, to: 4, pairs: [[a, b], [b, c]]}\n"
    "      - {from: 5, to: 9, pairs: [[c, d]]}\n",
}


def _cli_json(capsys, path, *argv) -> dict:
    code = main(["stability", str(path), "--json", *argv])
    out, _ = capsys.readouterr()
    assert code == 0
    return json.loads(out)


@pytest.mark.parametrize("form", sorted(FORMS))
def test_the_same_report_as_the_cli(tmp_path, capsys, form):
    path = tmp_path / "s.yaml"
    path.write_text(AGENTS + FORMS[form])
    scenario = load_scenario(path)
    report = analyze_scenario(scenario)
    cli = _cli_json(capsys, path)
    loop = scenario_loop(scenario)
    sources = {
        "topology_source": loop.source,
        "pinning_source": loop.pinning_source,
        "pinning_note": None,
    }
    assert {**report.to_dict(), **sources} == cli
    with_gain = analyze_scenario(scenario, gamma=2.5, beta=0.1)
    assert with_gain.to_dict() == {
        k: v for k, v in _cli_json(capsys, path, "--gamma", "2.5", "--beta", "0.1").items()
        if k not in sources
    }  # fmt: skip


def test_range_and_schedule_forms_are_analysed_as_the_controller_runs_them(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(AGENTS + FORMS["range"])
    loop = scenario_loop(load_scenario(path))
    # range 3.5 m on 1 m cells: the square's sides (3 m) are links, the diagonals (4.24 m) not
    assert isinstance(loop.topology, Topology) and "range" in loop.source
    undirected = np.maximum(loop.topology.adjacency, loop.topology.adjacency.T)
    assert undirected[0, 2] == 0 and undirected[0, 1] == 1 and undirected[1, 2] == 1
    report = analyze_scenario(load_scenario(path))
    assert report.pinned is not None and report.pinned.reached  # the leader is pinned

    path.write_text(AGENTS + FORMS["schedule"])
    loop = scenario_loop(load_scenario(path))
    assert isinstance(loop.topology, SwitchingTopology)
    report = analyze_scenario(load_scenario(path))
    assert isinstance(report, SwitchingStabilityReport)
    assert [r.pinned.reached for _, _, r in report.windows] == [True, False]


def test_gain_and_pinning_come_from_the_control_section(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(AGENTS + FORMS["edges"])
    scenario = load_scenario(path)
    report = analyze_scenario(scenario)
    assert report.gamma == 0.6 and report.gamma_given
    cycle = Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1))
    direct = analyze(cycle, gamma=0.6, pinning=[1, 0, 0, 0])
    assert report.to_dict() == direct.to_dict()
    assert report.gamma_exact == pytest.approx(math.sqrt(2) / 2) and not report.stable
    assert analyze_scenario(scenario, gamma=3.0).gamma == 3.0  # the argument wins


CROSSING = Path(__file__).resolve().parents[1] / "examples" / "scenarios" / "crossing-8x8.yaml"


@pytest.fixture(scope="module")
def crossing_plan(tmp_path_factory) -> Path:
    """A plan for crossing-8x8 (``control.plan.followers: paths``) from ``dpcopt solve --json``."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["solve", str(CROSSING), "--json"]) == 0
    path = tmp_path_factory.mktemp("plan") / "plan.json"
    path.write_text(out.getvalue())
    return path


def test_with_a_plan_every_agent_is_pinned_as_the_simulation_pins_it(crossing_plan):
    scenario = load_scenario(CROSSING)
    plan = read_plan(crossing_plan, scenario)
    report = analyze_scenario(scenario, plan=plan)
    gain = scenario.control["pinning"]
    topology = Topology(
        scenario.agent_names, config_from_scenario(scenario, plan=plan).topology.adjacency
    )
    direct = analyze(topology, gamma=scenario.control["gamma"], pinning=[gain] * 4)
    assert report.pinned.gamma_exact == pytest.approx(direct.pinned.gamma_exact)
    assert report.to_dict() == direct.to_dict()
    assert report.pinned.pinned_agents == scenario.agent_names
    # without the plan only the leader is pinned: another loop, another threshold, and a note
    leader_only = analyze(topology, gamma=scenario.control["gamma"], pinning=[gain, 0, 0, 0])
    assert analyze_scenario(scenario).to_dict() == leader_only.to_dict()
    assert leader_only.pinned.gamma_exact != pytest.approx(direct.pinned.gamma_exact)
    assert "--plan" in scenario_loop(scenario).note
    assert scenario_loop(scenario, plan=plan).note is None


def test_the_cli_with_a_plan_gives_the_same_report(capsys, crossing_plan):
    scenario = load_scenario(CROSSING)
    loop = scenario_loop(scenario, plan=read_plan(crossing_plan, scenario))
    cli = _cli_json(capsys, CROSSING, "--plan", str(crossing_plan))
    report = analyze_scenario(scenario, plan=read_plan(crossing_plan, scenario))
    assert cli.pop("topology_source") == loop.source
    assert cli.pop("pinning_source") == loop.pinning_source and "every agent" in loop.pinning_source
    assert cli.pop("pinning_note") is None
    assert cli == report.to_dict()
    main(["stability", str(CROSSING)])
    out, _ = capsys.readouterr()
    assert "pinning: the leader a only" in out and "note: " in out and "--plan" in out


@pytest.mark.parametrize(
    "text",
    [
        "{not json",
        '{"paths": 3}',
        '{"paths": {"a": [[0, 0]]}}',  # agents missing
        '{"paths": {"a": [[0, 0]], "b": [[2, 0]], "c": [[0, 2]], "d": [["x", 2]]}}',
    ],
)
def test_a_bad_plan_file_exits_2_with_one_line(tmp_path, capsys, text):
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    code = main(["stability", str(CROSSING), "--plan", str(bad)])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and str(bad) in err


def test_a_plan_needs_a_control_section(tmp_path, capsys, crossing_plan):
    path = tmp_path / "s.yaml"
    path.write_text(AGENTS + FORMS["pairs"])
    assert main(["stability", str(path), "--plan", str(crossing_plan)]) == 2
    assert main(["stability", "--topology", str(path), "--plan", str(crossing_plan)]) == 2
    _, err = capsys.readouterr()
    assert len(err.strip().splitlines()) == 2 and "Traceback" not in err
