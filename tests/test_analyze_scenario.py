"""``dpcopt.control.analyze_scenario``: the report ``dpcopt stability SCENARIO`` prints, from Python.

Every topology form of a ``control:`` section (fixed, range, schedule) and
the scenario's own communication pairs; the CLI's JSON is the oracle.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dpcopt.cli import main
from dpcopt.control import analyze_scenario
from dpcopt.control.stability import scenario_loop
from dpcopt.formation import SwitchingStabilityReport, SwitchingTopology, Topology, analyze
from dpcopt.loading import load_scenario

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
    assert {**report.to_dict(), "topology_source": scenario_loop(scenario).source} == cli
    with_gain = analyze_scenario(scenario, gamma=2.5, beta=0.1)
    assert with_gain.to_dict() == {
        k: v for k, v in _cli_json(capsys, path, "--gamma", "2.5", "--beta", "0.1").items()
        if k != "topology_source"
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
