"""DPC end to end: hand-derived optima, honesty of its statuses, options, history.

Every plan is re-checked by the independent validator (``dpcopt.validate``),
and the scenarios come with optima derived by hand in the comments.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXAMPLES, movingai_or_skip

import dpcopt
from dpcopt.dpc import HISTORY_KEYS, extended_horizon, solve_dpc
from dpcopt.errors import OptionError
from dpcopt.loading import load_scenario, scenario_from_mapping
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

MAPF = {"moves": 4, "cost": "time", "separation": 1.0, "separation_check": "steps"}


def _scenario(rows, agents, **options):
    return Scenario(
        grid=GridMap.from_rows(rows),
        agents=tuple(Agent(name, start, goal) for name, start, goal in agents),
        **options,
    )


# A corridor with a bay beside a's start. a must wait in the bay while b passes
# (b needs 5 moves and reaches (0, 0) at t = 5 at the earliest); a leaves the
# bay behind b at t = 5 and needs 4 more steps: a costs 9, b 5, optimum 14, and
# no plan exists below horizon 9. b ducking instead costs 7 + 9 = 16.
BAY = _scenario(["......", "@.@@@@"], [("a", (0, 0), (5, 0)), ("b", (5, 0), (0, 0))], **MAPF)
# A corridor with a two-cell passing place above it. Passing in the corridor
# is impossible, so one agent steps up and down again (+2 moves, no wait needed):
# optimum 7 + 5 = 12 against a bound of 10.
PASSING = _scenario(["@@..@@", "......"], [("a", (0, 1), (5, 1)), ("b", (5, 1), (0, 1))], **MAPF)
# A two-agent communication chain (pi = 2) around a wall two cells thick. b's
# own shortest route (8) runs below the wall, 3 or more away from any cell a can
# use on top: b must bend over the top (10) while a waits for it (free under the
# distance rule). a going below instead costs at least 12, so the optimum is
# 6 + 10 = 16 against a bound of 6 + 8 = 14.
CHAIN = _scenario(
    [".......", ".@@@@@.", ".@@@@@.", "......."],
    [("a", (0, 0), (6, 0)), ("b", (0, 2), (6, 2))],
    moves=4,
    cost="distance",
    communication=(CommunicationWindow(0, None, ((0, 1),), 2.0),),
)
# A corridor whose bay is in the middle: neither agent can fix a conflict alone
# (a must wait one step while b ducks, or the reverse): optimum 5 + 6 = 11.
COUPLED = _scenario([".....", "@@.@@"], [("a", (0, 0), (4, 0)), ("b", (4, 0), (0, 0))], **MAPF)


def _valid(scenario, result):
    check = validate_plan(scenario, result.path_array(), horizon=result.horizon)
    return check.valid, check.cost


@pytest.mark.parametrize("update", ["sequential", "synchronous"])
@pytest.mark.parametrize(
    ("name", "scenario", "optimum", "horizon"),
    [
        ("bay", BAY, 14.0, 9),
        ("passing", PASSING, 12.0, 7),
        ("chain", CHAIN, 16.0, 10),
        ("coupled", COUPLED, 11.0, None),
    ],
)
def test_dpc_reaches_the_hand_derived_optimum(name, scenario, optimum, horizon, update):
    r = dpcopt.solve(scenario, method="dpc", update=update)
    # the pair bound (dpcopt.bounds, DPC's bound=True) proves the hand-derived optimum
    assert r.status == "optimal" and r.bound_source == "pairs", r.message
    valid, cost = _valid(scenario, r)
    assert valid
    assert cost == pytest.approx(optimum)
    assert r.cost == pytest.approx(optimum)
    assert r.lower_bound == pytest.approx(optimum, abs=1e-6)  # the pair bound is tight here
    if horizon is not None:
        assert r.horizon == horizon


def test_the_bay_needs_a_longer_horizon_and_dpc_says_so():
    default = dpcopt.graph.default_horizon(BAY)
    assert default == 7 and extended_horizon(default) == 9
    r = dpcopt.solve(BAY, method="dpc")
    assert r.extra["horizons"] == [7, 9]
    assert "horizon extended from 7 to 9" in r.message


@pytest.mark.parametrize("horizon", [5, 6, 7, 8])
def test_a_horizon_too_short_is_never_feasible(horizon):
    # The bay has no plan below horizon 9 (see BAY); at a fixed horizon DPC may not extend it.
    r = dpcopt.solve(BAY.with_horizon(horizon), method="dpc", max_iterations=40)
    assert r.status == "unknown"
    assert r.violations, "the best plan seen is reported with its violations"
    assert r.horizon == horizon


def test_horizon_shorter_than_a_lone_agent_needs_is_infeasible():
    r = dpcopt.solve(BAY.with_horizon(4), method="dpc")
    assert r.status == "infeasible"
    assert "horizon 4 is too short" in r.message
    assert r.paths is None


def test_unreachable_goal_is_infeasible():
    s = _scenario(["..@.."], [("a", (0, 0), (4, 0))], **MAPF)
    r = dpcopt.solve(s, method="dpc")
    assert r.status == "infeasible"
    assert "unreachable" in r.message


@pytest.mark.parametrize(
    ("agents", "words"),
    [
        ([("a", (0, 0), (1, 0)), ("b", (4, 0), (3, 0))], "starts"),  # 4 apart at t = 0
        ([("a", (1, 0), (0, 0)), ("b", (3, 0), (4, 0))], "goals"),  # 4 apart at the end
    ],
)
def test_fixed_endpoints_that_break_communication_are_infeasible(agents, words):
    s = _scenario(
        ["....."], agents, moves=4, communication=(CommunicationWindow(0, None, ((0, 1),), 2.5),)
    )
    r = dpcopt.solve(s, method="dpc")
    assert r.status == "infeasible"
    assert words in r.message


def test_goals_closer_than_the_separation_are_infeasible():
    s = _scenario(
        ["....."], [("a", (0, 0), (2, 0)), ("b", (4, 0), (3, 0))], moves=4, separation=1.5
    )
    r = dpcopt.solve(s, method="dpc")
    assert r.status == "infeasible"
    assert "closer than r" in r.message


def test_a_plan_at_the_bound_is_claimed_optimal():
    s = _scenario(["....", "...."], [("a", (0, 0), (3, 0)), ("b", (0, 1), (3, 1))], **MAPF)
    r = dpcopt.solve(s, method="dpc")
    assert r.status == "optimal"
    assert r.cost == r.lower_bound == 6.0
    assert _valid(s, r)[0]


def test_same_seed_same_plan_and_history():
    s = load_scenario(EXAMPLES / "crossing-8x8.yaml")
    for update in ("sequential", "synchronous"):
        a = solve_dpc(s, update=update, seed=3, jitter=1e-3)
        b = solve_dpc(s, update=update, seed=3, jitter=1e-3)
        assert np.array_equal(a.paths, b.paths)
        clocks = ("time", "cpu_time")
        drop_time = [[(k, v) for k, v in h.items() if k not in clocks] for h in a.extra["history"]]
        assert drop_time == [
            [(k, v) for k, v in h.items() if k not in clocks] for h in b.extra["history"]
        ]


@pytest.mark.parametrize(
    "name", ["crossing-8x8.yaml", "switching-topology.yaml", "leader-three-followers.yaml"]
)
def test_example_scenarios_get_valid_plans(name):
    path = EXAMPLES / name
    if not path.is_file():
        pytest.skip(f"{name} not in examples/scenarios")
    s = load_scenario(path)
    r = dpcopt.solve(s, method="dpc")
    assert r.success, r.message
    valid, cost = _valid(s, r)
    assert valid
    assert cost >= r.lower_bound - 1e-9


def test_movingai_agents_under_mapf_conventions():
    root = movingai_or_skip()
    s = scenario_from_mapping(
        {
            "map": {"file": str(root / "maps" / "empty-8-8.map")},
            "agents": {"scen": str(root / "scens" / "empty-8-8-random-1.scen"), "count": 8},
        }
    )
    r = dpcopt.solve(s, method="dpc")
    assert r.success
    assert _valid(s, r)[0]
    assert r.cost >= 45  # the benchmark's optimum for these 8 agents (shared/benchmarks/README.md)


def test_time_limit_returns_the_best_plan_seen_as_unknown():
    r = dpcopt.solve(COUPLED, method="dpc", time_limit=1e-9)
    assert r.status == "unknown"
    assert "time limit" in r.message
    assert r.path_array().shape == (2, 7, 2)
    assert r.violations


def test_history_records_every_iteration():
    r = dpcopt.solve(PASSING, method="dpc", start="independent")
    history = r.extra["history"]
    assert all(set(h) == set(HISTORY_KEYS) for h in history)
    assert history[0]["iteration"] == 0 and history[0]["max_weight"] == 0.0
    assert history[0]["violation"] > 0 and history[0]["violated_pairs"] == 1
    assert [h["iteration"] for h in history] == list(range(len(history)))
    valid = [h for h in history if h["violation"] == 0]
    assert valid and valid[-1]["cost"] == r.cost
    assert all(h["violation"] == 0 for h in history if h["phase"] == "improve")


def test_history_of_both_stages_keeps_the_cheapest_valid_plan():
    r = dpcopt.solve(COUPLED, method="dpc")
    history = r.extra["history"]
    assert history[0]["phase"] == "start"
    assert [h["valid"] for h in history] == [h["violation"] == 0 for h in history]
    valid = [h["cost"] for h in history if h["valid"]]
    assert min(valid) == r.cost == history[-1]["best_cost"]
    assert r.extra["first_valid_time"] == next(h["time"] for h in history if h["valid"])


def test_progress_bar_goes_to_stderr(capsys):
    solve_dpc(PASSING, progress=True)
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "dpc" in captured.err
    solve_dpc(PASSING)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("update", "jacobi"),
        ("increment", "linear"),
        ("weights", "cells"),
        ("step", 0.0),
        ("step", float("nan")),
        ("avoid", -1.0),
        ("inertia", 1.0),
        ("max_iterations", -1),
        ("max_iterations", 2.5),
        ("seed", True),
        ("improve", "yes"),
        ("horizon", -3),
        ("patience", 0),
    ],
)
def test_bad_option_values_are_rejected_by_name(option, value):
    with pytest.raises(OptionError) as err:
        dpcopt.solve(PASSING, method="dpc", **{option: value})
    assert err.value.key == option


def test_unknown_options_are_rejected_by_the_front_door():
    with pytest.raises(OptionError, match="unknown option"):
        dpcopt.solve(PASSING, method="dpc", iterations=3)


def test_horizon_option_must_agree_with_the_scenario():
    with pytest.raises(OptionError, match="fixes the horizon"):
        solve_dpc(PASSING.with_horizon(7), horizon=9)
    r = solve_dpc(BAY, horizon=9)
    assert r.status == "optimal" and r.horizon == 9 and r.extra["horizons"] == [9]


def test_weight_scopes_on_the_coupled_corridor():
    # Per-pair weights alone cannot break this deadlock (every path of each agent
    # violates the other's); the per-step part moves the conflict until it resolves.
    assert solve_dpc(COUPLED, scope="pair", max_iterations=60, max_extensions=0).status == "unknown"
    for scope in ("step", "both"):
        assert solve_dpc(COUPLED, scope=scope).status == "optimal"  # by the pair bound


def test_horizon_options_mean_what_they_say():
    # an open horizon: start_horizon below the fewest steps starts at the fewest steps
    # (it does not "prove" infeasibility), and horizon= fixes the horizon, also when
    # solve_dpc is called directly
    s = Scenario(grid=GridMap.empty(6, 1), agents=(Agent("a", (0, 0), (5, 0)),))
    short = solve_dpc(s, start_horizon=3)
    assert short.status in ("optimal", "feasible") and short.horizon >= 5
    fixed = solve_dpc(s, horizon=5)
    assert fixed.horizon == 5 and fixed.extra["horizons"] == [5]
    assert solve_dpc(s, horizon=4).status == "infeasible"
