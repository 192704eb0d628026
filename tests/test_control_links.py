"""Range-based switching topology and a 3-D scenario end to end."""

from __future__ import annotations

import numpy as np

from dpcopt.control import (
    ControlConfig,
    Desired,
    PiecewiseLinearReference,
    RangeTopology,
    config_from_scenario,
    run_metrics,
    simulate,
)
from dpcopt.control.links import CommunicationModel
from dpcopt.scenario import Agent, GridMap, Scenario


def test_range_adjacency_is_symmetric_except_deaf_rows() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 10, (6, 3))
    a = RangeTopology(range=4.0, weight=0.5, deaf=(2,)).adjacency(p)
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1)
    expected = np.where((dist <= 4.0) & ~np.eye(6, dtype=bool), 0.5, 0.0)
    expected[2] = 0.0
    np.testing.assert_array_equal(a, expected)


def test_model_matrices_change_only_when_links_do() -> None:
    model = CommunicationModel(RangeTopology(range=2.0), np.array([1.0, 0.0]), l0=2.0)
    m1, e1 = model.matrices(0.0, np.array([[0.0, 0.0], [1.0, 0.0]]))
    m2, _ = model.matrices(0.1, np.array([[0.0, 0.0], [1.5, 0.0]]))
    m3, e3 = model.matrices(0.2, np.array([[0.0, 0.0], [3.0, 0.0]]))
    assert m1 is m2 and m3 is not m1 and model.switches == 1
    np.testing.assert_allclose(m1, [[-2.0, 1.0], [1.0, -1.0]])  # -(L + B)
    np.testing.assert_allclose(e1, [[-2.0, 2.0], [2.0, -2.0]])  # -l0 L
    np.testing.assert_allclose(e3, 0.0)


def test_a_link_forms_when_the_leader_comes_into_range() -> None:
    # the leader drives towards "far", which hears no one (and so stands still) until the
    # leader is within 10 m; then it joins the formation
    names = ("lead", "near", "far")
    ref = PiecewiseLinearReference.waypoints([(0.0, 0.0), (-40.0, 0.0)], speed=2.0)
    cfg = ControlConfig(
        names=names,
        position=[[0.0, 0.0], [0.0, 3.0], [-48.0, 0.0]],
        desired=Desired(ref, [[0.0, 0.0], [0.0, 3.0], [-6.0, 0.0]]),
        topology=RangeTopology(range=10.0, deaf=(0,)),
        duration=60.0,
        step=0.01,
    )
    run = simulate(cfg)
    assert run.switches >= 1
    before = run.t < 18.0  # the leader is 10 m from "far" at t = 19 s
    np.testing.assert_allclose(
        run.position[before, 2], np.broadcast_to([-48.0, 0.0], (before.sum(), 2))
    )
    assert np.abs(run.tracking_error()[-1]).max() < 0.05


def test_three_dimensional_scenario_end_to_end() -> None:
    s = Scenario(
        grid=GridMap.empty(20, 20),
        agents=(
            Agent("l", (10, 10), (10, 10)),
            Agent("a", (12, 10), (0, 0)),
            Agent("b", (10, 12), (1, 1)),
        ),
        control={
            "dimension": 3,
            "duration": 40.0,
            "r": 0.5,
            "R": 1.0,
            "gamma": 3.0,
            "reference": {"circle": {"centre": [10.0, 10.0, -5.0], "radius": 4.0, "period": 60.0}},
            "offsets": {"a": [0.0, 1.5, 0.0], "b": [0.0, -1.5, 1.0]},
            "obstacles": [
                {"centre": [5.0, 5.0], "radius": 1.0},
                {"centre": [15.0, 15.0, -5.0], "radius": 0.5},
            ],
            "topology": {"edges": [["a", "l", 1.0], ["b", "a", 1.0]]},
        },
    )
    cfg = config_from_scenario(s)
    assert cfg.dimension == 3 and cfg.position[:, 2].tolist() == [0.0, 0.0, 0.0]
    m = run_metrics(simulate(cfg))
    assert m["breaches"] == 0 and m["obstacle_entries"] == 0
    # b follows a, which follows the leader: no feed-forward, a small lag on the turn
    assert max(abs(v) for v in m["final_tracking_error"]["b"]) < 0.15
    assert len(m["tracking_error"]["b"][0]) == 4  # t, eps_x, eps_y, eps_z
