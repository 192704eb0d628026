"""Topologies: validation, Laplacian, direction of information flow, files, scenarios."""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.errors import InputError
from dpcopt.formation.topology import (
    SwitchingTopology,
    Topology,
    switching_topology_from_scenario,
    topology_from_scenario,
)
from dpcopt.formation.topology_files import load_topology, topology_from_mapping
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

NAMES3 = ("a", "b", "c")


@st.composite
def adjacencies(draw, max_agents: int = 7):
    k = draw(st.integers(1, max_agents))
    mask = draw(st.lists(st.booleans(), min_size=k * k, max_size=k * k))
    weights = draw(st.lists(st.floats(0.1, 5.0), min_size=k * k, max_size=k * k))
    a = np.array(mask, float).reshape(k, k) * np.array(weights).reshape(k, k)
    np.fill_diagonal(a, 0.0)
    return a


def _names(k: int) -> tuple[str, ...]:
    return tuple(f"v{i}" for i in range(k))


# -- Topology ------------------------------------------------------------------


def test_laplacian_rows_sum_to_zero_and_adjacency_is_read_only():
    t = Topology(NAMES3, [[0, 2, 0], [1, 0, 3], [0, 0, 0]])
    lap = t.laplacian()
    assert np.allclose(lap.sum(axis=1), 0)
    assert lap.tolist() == [[2, -2, 0], [-1, 4, -3], [0, 0, 0]]
    with pytest.raises(ValueError):
        t.adjacency[0, 1] = 5.0


@pytest.mark.parametrize(
    "adjacency, fragment",
    [
        ([[0, 1], [1, 0], [0, 0]], "shape"),
        ([[0, -1], [1, 0]], ">= 0"),
        ([[0, math.nan], [1, 0]], "finite"),
        ([[1, 1], [1, 0]], "self-loops"),
        ([["x", 1], [1, 0]], "numbers"),
    ],
)
def test_topology_rejects_bad_adjacency(adjacency, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        Topology(("a", "b"), adjacency)
    assert info.value.key == "adjacency"


@pytest.mark.parametrize("agents", [(), ("a", "a"), ("a", ""), ("a", 3), "ab"])
def test_topology_rejects_bad_agents(agents):
    with pytest.raises(InputError):
        Topology(agents, np.zeros((len(agents), len(agents))))


def test_networkx_edges_point_the_way_information_flows():
    # b uses a's information: a_ba > 0, so information flows a -> b
    t = Topology(("a", "b"), [[0, 0], [0.5, 0]])
    g = t.to_networkx()
    assert list(g.edges(data="weight")) == [("a", "b", 0.5)]
    assert t.has_spanning_tree() and t.spanning_tree_roots() == ("a",)


@settings(max_examples=60, deadline=None)
@given(adjacencies())
def test_spanning_tree_check_matches_reachability(a):
    t = Topology(_names(len(a)), a)
    g = t.to_networkx()
    # brute force: some agent from which information reaches every agent
    roots = [v for v in g.nodes if len(nx.descendants(g, v)) == len(a) - 1]
    assert t.has_spanning_tree() == bool(roots)
    assert set(t.spanning_tree_roots()) == set(roots)


def test_undirected_and_complete():
    u = Topology.undirected(NAMES3, [("a", "b"), (1, 2, 3.0)])
    assert u.is_symmetric()
    assert u.adjacency.tolist() == [[0, 1, 0], [1, 0, 3], [0, 3, 0]]
    c = Topology.complete(NAMES3, weight=2.0)
    assert c.laplacian().tolist() == [[4, -2, -2], [-2, 4, -2], [-2, -2, 4]]
    with pytest.raises(InputError, match="unknown agent"):
        Topology.undirected(NAMES3, [("a", "z")])


# -- SwitchingTopology -----------------------------------------------------------


def test_switching_at_holds_a_window_until_the_next_and_keeps_the_last():
    t1, t2 = Topology.complete(NAMES3), Topology(NAMES3, np.zeros((3, 3)))
    s = SwitchingTopology(NAMES3, ((0, 4, t1), (5, 9, t2)))
    assert s.at(0) is t1 and s.at(4) is t1 and s.at(4.99) is t1
    assert s.at(5) is t2 and s.at(100) is t2
    with pytest.raises(ValueError):
        s.at(-1)
    assert s.union().adjacency.tolist() == t1.adjacency.tolist()


def test_switching_union_takes_edges_of_every_mode_with_the_largest_weight():
    m1 = Topology(("a", "b"), [[0, 2], [0, 0]])
    m2 = Topology(("a", "b"), [[0, 1], [3, 0]])
    u = SwitchingTopology(("a", "b"), ((0, 1, m1), (2, 3, m2))).union()
    assert u.adjacency.tolist() == [[0, 2], [3, 0]]


@pytest.mark.parametrize(
    "windows, fragment",
    [
        ((), "at least one"),
        (((0, 5, "x"),), "Topology"),
        (((5, 1, None),), "Topology"),
        (((0, 5, Topology.complete(NAMES3)), (5, 9, Topology.complete(NAMES3))), "overlaps"),
        (((3, 1, Topology.complete(NAMES3)),), "before it starts"),
        (((0, 1, Topology.complete(("x", "y", "z"))),), "other agents"),
        (((math.nan, 1, Topology.complete(NAMES3)),), "finite"),
    ],
)
def test_switching_rejects_bad_windows(windows, fragment):
    with pytest.raises(InputError, match=fragment):
        SwitchingTopology(NAMES3, windows)


# -- files -------------------------------------------------------------------------


def test_mapping_with_edges_and_default_weight():
    t = topology_from_mapping({"agents": ["a", "b", "c"], "edges": [["b", "a", 0.5], ["c", "b"]]})
    assert t.adjacency.tolist() == [[0, 0, 0], [0.5, 0, 0], [0, 1, 0]]


def test_mapping_with_schedule():
    s = topology_from_mapping(
        {
            "agents": ["a", "b"],
            "schedule": [
                {"from": 0, "to": 9, "edges": [["b", "a", 1]]},
                {"from": 10, "to": 20.5, "edges": []},
            ],
        }
    )
    assert isinstance(s, SwitchingTopology)
    assert [w[:2] for w in s.windows] == [(0.0, 9.0), (10.0, 20.5)]
    assert s.at(15).adjacency.sum() == 0


@pytest.mark.parametrize(
    "data, key, fragment",
    [
        ([1, 2], None, "mapping"),
        ({"agents": ["a"], "edges": [], "colour": 1}, "colour", "unknown key"),
        ({"edges": []}, "agents", "missing"),
        ({"agents": ["a", "b"]}, "edges/schedule", "exactly one"),
        ({"agents": ["a", "b"], "edges": [], "schedule": []}, "edges/schedule", "exactly one"),
        ({"agents": ["a", 1], "edges": []}, "agents[1]", "string"),
        ({"agents": ["a", "a"], "edges": []}, "agents[1]", "duplicate"),
        ({"agents": ["a", "b"], "edges": [["a", "z", 1]]}, "edges[0][1]", "unknown agent"),
        ({"agents": ["a", "b"], "edges": [["a", "a", 1]]}, "edges[0]", "self-loop"),
        ({"agents": ["a", "b"], "edges": [["a", "b", 0]]}, "edges[0][2]", "> 0"),
        ({"agents": ["a", "b"], "edges": [["a", "b", -1]]}, "edges[0][2]", "> 0"),
        ({"agents": ["a", "b"], "edges": [["a", "b", math.nan]]}, "edges[0][2]", "> 0"),
        ({"agents": ["a", "b"], "edges": [["a", "b", True]]}, "edges[0][2]", "> 0"),
        ({"agents": ["a", "b"], "edges": [["a", "b", "1"]]}, "edges[0][2]", "> 0"),
        ({"agents": ["a", "b"], "edges": [["a", "b"], ["a", "b"]]}, "edges[1]", "duplicate"),
        ({"agents": ["a", "b"], "edges": [["a"]]}, "edges[0]", "expected"),
        ({"agents": ["a", "b"], "edges": [[0, 1]]}, "edges[0]", "names"),
        ({"agents": ["a", "b"], "edges": "a-b"}, "edges", "list"),
        ({"agents": ["a"], "schedule": []}, "schedule", "non-empty"),
        ({"agents": ["a"], "schedule": [{"from": 0, "to": 1}]}, "schedule[0].edges", "missing"),
        (
            {"agents": ["a"], "schedule": [{"from": 0, "to": 1, "edges": [], "x": 0}]},
            "schedule[0].x",
            "unknown key",
        ),
        (
            {"agents": ["a"], "schedule": [{"from": 2, "to": 1, "edges": []}]},
            "schedule[0].to",
            "before it starts",
        ),
        (
            {
                "agents": ["a"],
                "schedule": [
                    {"from": 0, "to": 5, "edges": []},
                    {"from": 5, "to": 9, "edges": []},
                ],
            },
            "schedule[1].from",
            "overlaps",
        ),
        (
            {"agents": ["a"], "schedule": [{"from": "0", "to": 1, "edges": []}]},
            "schedule[0].from",
            "number",
        ),
    ],
)
def test_mapping_errors_name_file_key_and_value(data, key, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        topology_from_mapping(data, file="topo.yaml")
    assert info.value.file == "topo.yaml"
    assert info.value.key == key
    assert str(info.value).startswith("topo.yaml: ")
    assert "\n" not in str(info.value)


def test_load_yaml_and_json_give_the_same_topology(tmp_path):
    data = {"agents": ["a", "b", "c"], "edges": [["b", "a", 1.5], ["c", "a", 1]]}
    (tmp_path / "t.json").write_text(json.dumps(data))
    (tmp_path / "t.yaml").write_text("agents: [a, b, c]\nedges:\n  - [b, a, 1.5]\n  - [c, a, 1]\n")
    from_json = load_topology(tmp_path / "t.json")
    from_yaml = load_topology(tmp_path / "t.yaml")
    assert from_json == from_yaml and hash(from_json) == hash(from_yaml)
    assert from_yaml.agents == ("a", "b", "c")


def test_load_reports_syntax_errors_with_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("agents: [a, b\nedges: []\n")
    with pytest.raises(InputError, match="line") as info:
        load_topology(bad)
    assert info.value.file == str(bad)
    bad_json = tmp_path / "bad.json"
    bad_json.write_text('{"agents": ["a"],\n "edges": [}')
    with pytest.raises(InputError, match="line 2"):
        load_topology(bad_json)
    with pytest.raises(InputError, match="not found"):
        load_topology(tmp_path / "missing.yaml")


def test_load_value_errors_name_the_file(tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text("agents: [a, b]\nedges: [[a, b, -2]]\n")
    with pytest.raises(InputError) as info:
        load_topology(p)
    assert info.value.file == str(p) and info.value.key == "edges[0][2]"


# -- scenarios -------------------------------------------------------------------------


def _scenario(communication=(), horizon=None):
    agents = tuple(Agent(n, (i, 0), (i, 1)) for i, n in enumerate(NAMES3))
    return Scenario(
        grid=GridMap.empty(4, 2), agents=agents, communication=communication, horizon=horizon
    )


def test_scenario_without_communication_gives_the_complete_graph():
    t = topology_from_scenario(_scenario())
    assert t.agents == NAMES3
    assert t.adjacency.tolist() == Topology.complete(NAMES3).adjacency.tolist()


def test_scenario_pairs_give_an_undirected_unit_topology():
    s = _scenario((CommunicationWindow(0, None, ((0, 1),), 2.0),))
    t = topology_from_scenario(s)
    assert t.adjacency.tolist() == [[0, 1, 0], [1, 0, 0], [0, 0, 0]]
    assert not t.has_spanning_tree()


def test_scenario_schedule_per_step_and_switching():
    windows = (
        CommunicationWindow(0, 2, ((0, 1), (1, 2)), 2.0),
        CommunicationWindow(3, 5, ((0, 2),), 3.0),
    )
    s = _scenario(windows, horizon=5)
    assert topology_from_scenario(s, 2).adjacency.tolist() == [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
    assert topology_from_scenario(s, 3).adjacency.tolist() == [[0, 0, 1], [0, 0, 0], [1, 0, 0]]
    assert topology_from_scenario(s, 9).adjacency[0, 2] == 1  # the last window stays active
    sw = switching_topology_from_scenario(s)
    assert [w[:2] for w in sw.windows] == [(0.0, 2.0), (3.0, 5.0)]
    for t in range(6):
        assert np.array_equal(sw.at(t).adjacency, topology_from_scenario(s, t).adjacency)
    with pytest.raises(InputError):
        topology_from_scenario(s, -1)


def test_unscheduled_scenario_gives_one_window_to_the_end():
    sw = switching_topology_from_scenario(_scenario())
    assert len(sw.windows) == 1 and math.isinf(sw.windows[0][1])
