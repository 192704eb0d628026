"""The control: section: defaults, every kind of reference/topology, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dpcopt.control import RangeTopology, config_from_scenario, simulate
from dpcopt.control.parse import grid_boxes
from dpcopt.errors import InputError, PlanError
from dpcopt.formation.topology import SwitchingTopology, Topology
from dpcopt.loading import load_scenario
from dpcopt.plan import Plan
from dpcopt.plan_io import read_plan
from dpcopt.scenario import Agent, GridMap, Scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenarios"


def _scenario(control, *, rows=None, separation=0.0) -> Scenario:
    grid = GridMap.from_rows(rows) if rows else GridMap.empty(12, 12)
    agents = (
        Agent("lead", (1, 1), (9, 9)),
        Agent("f1", (3, 1), (9, 7)),
        Agent("f2", (1, 3), (7, 9)),
    )
    return Scenario(
        grid=grid, agents=agents, separation=separation, control=control, source="s.yaml"
    )


def _error(control, **kw) -> InputError:
    with pytest.raises(InputError) as info:
        config_from_scenario(_scenario(control, **kw))
    return info.value


def test_defaults() -> None:
    cfg = config_from_scenario(_scenario(None, separation=1.0))
    assert cfg.r == 1.0 and cfg.R == 3.0 and cfg.gamma == 2.0 and cfg.step == 0.01
    assert cfg.duration == 350.0 and cfg.record_every == 10 and cfg.leader == 0
    assert isinstance(cfg.topology, Topology) and cfg.topology.adjacency.sum() == 6
    np.testing.assert_allclose(cfg.position, [[1.5, 1.5], [3.5, 1.5], [1.5, 3.5]])
    np.testing.assert_allclose(cfg.desired.at(100.0)[0], cfg.position)  # hold the start
    assert cfg.pinning.tolist() == [1.0, 0.0, 0.0] and cfg.feedforward.tolist() == [
        True,
        False,
        False,
    ]
    assert len(cfg.obstacles) == 0


@pytest.mark.parametrize(
    ("control", "key", "fragment"),
    [
        ({"gama": 2}, "control.gama", "unknown key"),
        ({"gamma": "fast"}, "control.gamma", "expected a finite number"),
        ({"gamma": 0}, "control.gamma", "> 0"),
        ({"r": 2.0, "R": 1.5}, "control.r", "r < R"),
        ({"duration": 1.005, "step": 0.01}, "control.duration", "multiple of step"),
        ({"dimension": 4}, "control.dimension", "2 or 3"),
        ({"leader": "boss"}, "control.leader", "unknown agent"),
        ({"offsets": {"f9": [0, 0]}}, "control.offsets.f9", "unknown agent"),
        ({"offsets": {"f1": [0, 0, 0]}}, "control.offsets.f1", "2 finite numbers"),
        ({"reference": {"line": {}}}, "control.reference.line", "unknown key"),
        (
            {"reference": {"circle": {"centre": [0, 0], "radius": -1, "period": 5}}},
            "control.reference.circle.radius",
            "> 0",
        ),
        ({"topology": {"edges": [["f1", "zed"]]}}, "control.topology.edges[0][1]", "unknown agent"),
        ({"topology": {"range": 0}}, "control.topology.range", "> 0"),
        (
            {"initial": {"position": {"f1": [0, 0]}, "tracking_error": {"f1": [1, 1]}}},
            "control.initial.tracking_error",
            "not both",
        ),
        ({"initial": {"position": {"f1": [1.6, 1.5]}}}, "control.initial.position", "apart"),
        (
            {"obstacles": [{"centre": [3.5, 1.5], "radius": 0.5}]},
            "control.initial.position",
            "obstacle",
        ),
        ({"tracking_times": [10, 400]}, "control.tracking_times", "after the end"),
        ({"saturation": True}, "control.saturation", "number"),
    ],
)
def test_errors_name_file_key_and_value(control, key, fragment) -> None:
    err = _error(control)
    assert err.key == key, str(err)
    assert fragment in str(err)
    assert err.file == "s.yaml"


def test_a_start_inside_a_barrier_is_fine_without_avoidance() -> None:
    cfg = config_from_scenario(
        _scenario(
            {"initial": {"position": {"f1": [1.6, 1.5]}}, "avoidance": False, "duration": 0.1}
        )
    )
    assert simulate(cfg).breaches == 1


def test_reference_topology_and_obstacle_kinds() -> None:
    rows = ["............"] * 5 + ["....@@......", "....@@......"] + ["............"] * 5
    cfg = config_from_scenario(
        _scenario(
            {
                "cell_size": 2.0,
                "reference": {"waypoints": {"points": [[3, 3], [13, 3]], "speed": 2.0}},
                "topology": {"range": 8.0, "weight": 0.5},
                "obstacles": [{"centre": [20, 20], "radius": 1.5}, {"box": [[0, 20], [2, 22]]}],
                "initial": {
                    "tracking_error": {"f1": [1.0, -1.0]},
                    "velocity": {"f2": [0.5, 0]},
                    "estimate_error": {"f2": [0.2, 0.1]},
                },
            },
            rows=rows,
        )
    )
    assert isinstance(cfg.topology, RangeTopology) and cfg.topology.deaf == (0,)
    assert cfg.obstacles.num_round == 1 and cfg.obstacles.num_boxes == 2
    np.testing.assert_allclose(cfg.obstacles.box_lo[1], [8.0, 10.0])  # the 2x2 block, merged
    np.testing.assert_allclose(cfg.desired.at(2.5)[0][0], [8.0, 3.0])
    np.testing.assert_allclose(cfg.desired.at(0.0)[0][1] - cfg.position[1], [1.0, -1.0])
    np.testing.assert_allclose(cfg.estimate[2] - cfg.position[2], [0.2, 0.1])
    sched = config_from_scenario(
        _scenario(
            {
                "topology": {
                    "schedule": [
                        {"from": 0, "to": 9.99, "edges": [["f1", "lead"], ["f2", "lead"]]},
                        {"from": 10, "to": 400, "edges": [["f1", "lead"], ["f2", "f1"]]},
                    ]
                }
            }
        )
    )
    assert isinstance(sched.topology, SwitchingTopology)


def test_grid_boxes_merge_runs_and_rows() -> None:
    g = GridMap.from_rows(["@@..@", "@@..@", ".....", "..@@."])
    assert grid_boxes(g, 1.0) == [
        ((0.0, 0.0), (2.0, 2.0)),
        ((4.0, 0.0), (5.0, 2.0)),
        ((2.0, 3.0), (4.0, 4.0)),
    ]


def test_plan_reference_and_followers_modes(tmp_path: Path) -> None:
    plan = {
        "status": "feasible",
        "horizon": 2,
        "paths": {
            "lead": [[1, 1], [2, 1], [3, 1]],
            "f1": [[3, 1], [4, 1], [5, 1]],
            "f2": [[1, 3], [2, 3], [3, 3]],
        },
    }
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    s = _scenario({"plan": {"speed": 0.5}})
    paths = read_plan(path, s)
    cfg = config_from_scenario(s, plan=paths)
    assert cfg.duration == pytest.approx(4.0 + 30.0)  # 2 steps of 1 m at 0.5 m/s, plus the tail
    np.testing.assert_allclose(cfg.desired.at(1.0)[0][0], [2.0, 1.5])
    both = config_from_scenario(
        _scenario({"plan": {"step_time": 3.0, "followers": "paths"}}), plan=paths
    )
    assert both.pinning.tolist() == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(both.desired.at(6.0)[0], [[3.5, 1.5], [5.5, 1.5], [3.5, 3.5]])
    with pytest.raises(PlanError, match="missing path"):
        Plan.from_any(_two("lead", "f1"), {"lead": [[0, 0]]})
    with pytest.raises(PlanError, match="cells like the other"):
        Plan.from_any(_two("a", "b"), {"a": [[0, 0]], "b": [[0, 0], [1, 0]]})


def _two(a: str, b: str) -> Scenario:
    return Scenario(
        grid=GridMap.empty(3, 1), agents=(Agent(a, (0, 0), (1, 0)), Agent(b, (2, 0), (2, 0)))
    )


def test_paper_scenarios_load_with_table_1_initial_errors() -> None:
    for name in ("paper-circle.yaml", "paper-circle-obstacles.yaml"):
        cfg = config_from_scenario(load_scenario(EXAMPLES / name))
        e0 = cfg.desired.at(0.0)[0] - cfg.position
        np.testing.assert_allclose(e0, [[21, 7], [20, 28], [-19, 27.7], [-20, 15]])
        assert cfg.r == 1.0 and cfg.duration == 350.0
    assert len(cfg.obstacles) == 4
