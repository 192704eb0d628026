"""The milp method end to end: infeasibility, time limits, warm starts, the MAPF reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dpcopt
from dpcopt.cli.common import exit_code
from dpcopt.loading import scenario_from_mapping
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

MOVINGAI = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai"


def crossing() -> Scenario:
    """The 2x2 formation crossing to its mirror image (examples/scenarios/crossing-8x8.yaml)."""
    pairs = tuple((k, l) for k in range(4) for l in range(k + 1, 4))
    agents = (
        Agent("a", (0, 0), (7, 7)),
        Agent("b", (2, 0), (5, 7)),
        Agent("c", (0, 2), (7, 5)),
        Agent("d", (2, 2), (5, 5)),
    )
    return Scenario(
        grid=GridMap.empty(8, 8),
        agents=agents,
        moves=8,
        cost="distance",
        horizon=14,
        separation=1.0,
        communication=(CommunicationWindow(0, None, pairs, 3.0),),
    )


def swap_in_corridor(horizon: int) -> Scenario:
    return Scenario(
        grid=GridMap.empty(3, 1),
        agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (0, 0))),
        moves=4,
        cost="time",
        horizon=horizon,
        separation=1.0,
        separation_check="steps",
    )


def test_too_short_a_horizon_is_infeasible():
    s = Scenario(grid=GridMap.empty(5, 1), agents=(Agent("a", (0, 0), (4, 0)),), horizon=3)
    for method in ("milp", "lp"):
        r = dpcopt.solve(s, method=method)
        assert r.status == "infeasible" and exit_code(r) == 1
        assert "horizon 3 is too short" in r.message
        assert r.paths is None and r.lower_bound is None


@pytest.mark.parametrize("strategy", ["budget", "direct"])
def test_constraints_that_no_plan_meets_are_proved_infeasible(strategy):
    r = dpcopt.solve(swap_in_corridor(5), method="milp", strategy=strategy)
    assert r.status == "infeasible", r.message
    assert r.paths is None


def test_a_tight_time_limit_gives_a_consistent_status_and_bound():
    s = crossing()
    alone = dpcopt.solve(s, method="independent").lower_bound
    r = dpcopt.solve(s, method="milp", time_limit=0.3)
    assert r.status in ("optimal", "feasible", "unknown")
    assert r.lower_bound is not None and r.lower_bound >= alone - 1e-9
    if r.status == "optimal":
        assert r.lower_bound == pytest.approx(r.cost)
    elif r.status == "feasible":
        assert not r.violations and r.lower_bound <= r.cost + 1e-9
        assert r.gap == pytest.approx((r.cost - r.lower_bound) / r.cost)
    else:
        assert r.paths is None and r.cost is None
    if r.status != "optimal":
        assert "time limit" in r.message


def test_model_size_is_reported():
    # cold: with DPC's plan the pair bound alone proves it optimal, no model is built
    r = dpcopt.solve(_two_way_scenario(), method="milp", warm_start=None, joint=False)
    size = r.extra["model"]
    for key in ("variables", "constraints", "nonzeros", "build_time"):
        assert size[key] >= 0
    assert size["variables"] > 0 and r.extra["solve_time"] >= 0
    assert r.extra["models"] and "raw_status" in r.extra["models"][0]


def _two_way_scenario() -> Scenario:
    return Scenario(
        grid=GridMap.empty(4, 2),
        agents=(Agent("a", (0, 0), (3, 0)), Agent("b", (3, 0), (0, 0))),
        moves=4,
        cost="time",
        horizon=6,
        separation=1.0,
        separation_check="steps",
    )


def test_a_valid_warm_start_is_used_and_the_optimum_is_unchanged():
    s = _two_way_scenario()
    cold = dpcopt.solve(s, method="milp")
    warm = dpcopt.solve(s, method="milp", warm_start=cold)
    assert warm.status == "optimal" and warm.cost == cold.cost
    assert warm.extra["warm_start"]["used"] is True
    short = cold.path_array()[:, : 6 + 1]  # a plan may be shorter than the horizon: agents wait
    warm = dpcopt.solve(s, method="milp", warm_start=short, strategy="direct")
    assert warm.status == "optimal" and warm.cost == cold.cost
    assert any(m["start"] for m in warm.extra["models"])  # handed to HiGHS through highspy


def test_an_invalid_warm_start_is_ignored():
    s = _two_way_scenario()
    crash = np.array(
        [
            [[0, 0], [1, 0], [2, 0], [3, 0]] + [[3, 0]] * 3,
            [[3, 0], [2, 0], [1, 0], [0, 0]] + [[0, 0]] * 3,
        ]
    )
    r = dpcopt.solve(s, method="milp", warm_start=crash)
    assert r.status == "optimal" and r.extra["warm_start"]["used"] is False


def test_warm_start_from_dpc():
    r = dpcopt.solve(crossing(), method="milp", warm_start="dpc", time_limit=120)
    assert r.extra["warm_start"]["source"] == "dpc"
    assert r.status in ("optimal", "feasible")
    assert r.lower_bound <= r.cost + 1e-9


def test_movingai_empty_8_8_random_1_with_8_agents_costs_45():
    if not MOVINGAI.is_dir():
        pytest.skip(f"MovingAI data not found at {MOVINGAI} (shared/ lies beside the repository)")
    s = scenario_from_mapping(
        {
            "map": {"file": str(MOVINGAI / "maps" / "empty-8-8.map")},
            "agents": {"scen": str(MOVINGAI / "scens" / "empty-8-8-random-1.scen"), "count": 8},
        }
    )
    assert (s.moves, s.cost, s.separation, s.separation_check) == (4, "time", 1.0, "steps")
    r = dpcopt.solve(s, method="milp", time_limit=120)
    assert r.status == "optimal" and not r.violations
    assert r.cost == 45


@pytest.mark.parametrize("max_split", [0, 16])
def test_a_pair_that_cannot_meet_its_constraints_makes_the_team_infeasible(monkeypatch, max_split):
    import formulations.search as search

    monkeypatch.setattr(search, "MAX_SPLIT", max_split)  # 0: pair bounds decide it
    s = Scenario(
        grid=GridMap.from_rows(["...", "@@@", "..."]),
        agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (0, 0)), Agent("c", (0, 2), (2, 2))),
        moves=4,
        cost="time",
        horizon=4,
        separation=1.0,
        separation_check="steps",
    )
    r = dpcopt.solve(s, method="milp")
    assert r.status == "infeasible", r.message
