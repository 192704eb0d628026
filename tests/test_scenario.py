"""Loading scenarios: YAML and JSON alike, maps, .scen agents, MAPF defaults, schedules."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES, movingai_or_skip

from dpcopt import load_scenario, scenario_from_mapping
from dpcopt.errors import ScenarioError
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.name)
def test_examples_load_and_json_equals_yaml(path, tmp_path):
    s = load_scenario(path)
    assert s.num_agents >= 1
    as_json = tmp_path / (path.stem + ".json")
    as_json.write_text(json.dumps(yaml.safe_load(path.read_text())))
    t = load_scenario(as_json)
    assert t.agents == s.agents and t.communication == s.communication
    assert (t.grid.free == s.grid.free).all()


def test_arrays_are_read_only():
    s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 0), (2, 2)),))
    with pytest.raises(ValueError):
        s.grid.free[0, 0] = False
    with pytest.raises(ValueError):
        s.communication_limits(3)[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        s.moves = 4  # frozen


def test_listed_defaults_and_mapf_defaults(write):
    movingai = movingai_or_skip()
    s = scenario_from_mapping(
        {"map": {"size": [5, 5]}, "agents": [{"name": "a", "start": [0, 0], "goal": [4, 4]}]}
    )
    assert (s.moves, s.cost, s.separation, s.separation_check) == (8, "distance", 0.0, "motion")
    m = scenario_from_mapping(
        {
            "map": {"file": str(movingai / "maps" / "empty-8-8.map")},
            "agents": {"scen": str(movingai / "scens" / "empty-8-8-random-1.scen"), "count": 8},
        }
    )
    assert (m.moves, m.cost, m.separation, m.separation_check) == (4, "time", 1.0, "steps")
    assert m.num_agents == 8 and m.agent_names[0] == "a0"
    # Explicit keys win over the MAPF conventions.
    n = scenario_from_mapping(
        {
            "map": {"file": str(movingai / "maps" / "empty-8-8.map")},
            "agents": {"scen": str(movingai / "scens" / "empty-8-8-random-1.scen"), "count": 3},
            "moves": 8,
            "constraints": {"separation": 0},
        }
    )
    assert n.moves == 8 and n.separation == 0.0


def test_scen_rows_match_the_file():
    movingai = movingai_or_skip()
    scen = movingai / "scens" / "random-32-32-10-random-1.scen"
    s = scenario_from_mapping(
        {
            "map": {"file": str(movingai / "maps" / "random-32-32-10.map")},
            "agents": {"scen": str(scen), "count": 5},
        }
    )
    line = scen.read_text().splitlines()[1].split("\t")
    assert s.agents[0].start == (int(line[4]), int(line[5]))
    assert s.agents[0].goal == (int(line[6]), int(line[7]))


def test_schedule_limits_and_override():
    s = load_scenario(EXAMPLES / "switching-topology.yaml")
    lim = s.communication_limits(s.horizon)
    a, b, c = (s.index_of(n) for n in "abc")
    assert lim[0, a, b] == 3.0 and lim[6, b, c] == 3.0 and np.isinf(lim[7, a, b])
    assert lim[7, a, c] == 4.0 and lim[16, c, a] == 4.0 and np.isinf(lim[3, a, c])


def test_pairs_all_and_explicit():
    s = scenario_from_mapping(
        {
            "map": {"size": [6, 2]},
            "agents": [{"name": n, "start": [i, 0], "goal": [i, 1]} for i, n in enumerate("xyz")],
            "constraints": {"communication": {"distance": 2.5, "pairs": "all"}},
        }
    )
    assert s.communication[0].pairs == ((0, 1), (0, 2), (1, 2))
    t = scenario_from_mapping(
        {
            "map": {"size": [6, 2]},
            "agents": [{"name": n, "start": [i, 0], "goal": [i, 1]} for i, n in enumerate("xyz")],
            "constraints": {"communication": {"distance": 2.5, "pairs": [["z", "x"], ["x", "z"]]}},
        }
    )
    assert t.communication[0].pairs == ((0, 2),)


def test_zero_separation_means_none_but_zero_distance_is_an_error():
    base = {"map": {"size": [3, 1]}, "agents": [{"name": "a", "start": [0, 0], "goal": [2, 0]}]}
    s = scenario_from_mapping({**base, "constraints": {"separation": 0}})
    assert s.separation == 0.0
    with pytest.raises(ScenarioError, match="distance"):
        Scenario(
            grid=GridMap.empty(3, 1),
            agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (1, 0), (0, 0))),
            communication=(CommunicationWindow(0, None, ((0, 1),), 0.0),),
        )


def test_errors_are_value_errors_with_file_key_value(write):
    p = write("s.yaml", "map: {size: [3, 3]}\nagents: [{name: a, start: [9, 9], goal: [0, 0]}]\n")
    with pytest.raises(ValueError) as info:
        load_scenario(p)
    err = info.value
    assert isinstance(err, ScenarioError)
    assert err.file == str(p) and err.key == "agents[0].start" and err.value == [9, 9]


def test_scenarios_pickle_with_their_control_section_and_compare_equal():
    # Dask tasks and the protocol's agent processes ship scenarios as values
    import pickle

    s = load_scenario(EXAMPLES / "paper-circle.yaml")
    t = pickle.loads(pickle.dumps(s))
    assert t == s and t.grid == s.grid and hash(t.grid) == hash(s.grid)
    assert dict(t.control) == dict(s.control)
    with pytest.raises(TypeError):
        t.control["gamma"] = 0  # still read-only after the trip
    assert GridMap.empty(3, 2) != GridMap.empty(2, 3)
