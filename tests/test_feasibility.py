"""The front door's cheap checks: infeasibility proofs and the memory estimate."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.errors import InputError
from dpcopt.feasibility import preflight, quick_infeasibility
from dpcopt.memory import DEFAULT_MEMORY_LIMIT_GB, check_memory, estimate_memory
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario


def _two(a, b, ga, gb, *, width=12, rows=None, **kw) -> Scenario:
    grid = GridMap.from_rows(rows) if rows else GridMap.empty(width, 3)
    return Scenario(grid=grid, agents=(Agent("a", a, ga), Agent("b", b, gb)), **kw)


def _link(first, last, pi):
    return CommunicationWindow(first, last, ((0, 1),), pi)


@pytest.mark.parametrize(
    ("scenario", "pattern"),
    [
        (
            _two((0, 0), (9, 0), (0, 1), (9, 1), communication=(_link(0, None, 3.0),)),
            "the starts of 'a' and 'b' are 9 apart at step 0, beyond the communication distance 3",
        ),
        (
            _two((0, 0), (3, 0), (0, 1), (11, 1), communication=(_link(0, None, 4.0),)),
            "the goals of 'a' and 'b' are 11 apart at the last step",
        ),
        (
            # a window that opens at step 2: 11 apart, they close at most 2 sqrt(2) per step
            _two(
                (0, 0),
                (11, 0),
                (0, 0),
                (11, 0),
                horizon=6,
                communication=(_link(0, 1, 20.0), _link(2, 2, 3.0), _link(3, 6, 20.0)),
            ),
            "cannot close to the communication distance 3 by step 2",
        ),
        (
            _two((0, 0), (1, 0), (5, 0), (9, 0), separation=1.5),
            "the starts of 'a' and 'b' are 1 apart .*closer than r = 1.5",
        ),
        (
            _two((0, 0), (0, 2), (4, 0), (5, 0), separation=1.5),
            "the goals of 'a' and 'b' are 1 apart .*closer than r = 1.5",
        ),
        (
            _two((0, 0), (0, 2), (2, 0), (3, 2), rows=[".@..", ".@..", ".@.."]),
            "the goal of agent 'a' is unreachable from its start",
        ),
        (
            _two((0, 0), (0, 2), (11, 0), (1, 2), horizon=10),
            "horizon 10 is too short: agent 'a' needs at least 11 steps",
        ),
        (
            # around a wall: 2 cells apart, 6 moves
            _two((0, 0), (3, 2), (2, 0), (3, 1), rows=[".@..", ".@..", "...."], horizon=5),
            "horizon 5 is too short: agent 'a' needs at least 6 steps",
        ),
    ],
)
def test_each_reason(scenario, pattern):
    import re

    reason = quick_infeasibility(scenario)
    assert reason is not None and re.search(pattern, reason), reason
    r = dpcopt.solve(scenario, method="independent")
    assert r.status == "infeasible" and r.message == reason


def test_a_solvable_scenario_has_no_reason():
    s = _two((0, 0), (2, 0), (9, 0), (11, 0), separation=1.0, communication=(_link(0, None, 3.0),))
    assert quick_infeasibility(s) is None
    assert preflight(s, "dpc") is None


# Soundness: a reason is a proof, so the exact MILP (without the front door's checks)
# must never find a plan where quick_infeasibility says there is none.
@st.composite
def small_scenarios(draw):
    w, h = draw(st.integers(2, 5)), draw(st.integers(1, 3))
    free = [[draw(st.booleans()) or draw(st.booleans()) for _ in range(w)] for _ in range(h)]
    cells = [(x, y) for y in range(h) for x in range(w) if free[y][x]]
    assume(len(cells) >= 2)
    picks = draw(st.permutations(range(len(cells))))
    goals = draw(st.permutations(range(len(cells))))
    horizon = draw(st.integers(1, 5))
    split = draw(st.integers(0, horizon))
    pi1, pi2 = draw(st.sampled_from([1.0, 1.5, 2.0, 3.0])), draw(st.sampled_from([1.0, 2.0, 4.0]))
    sep = draw(st.sampled_from([0.0, 1.0, 1.5]))
    assume(sep == 0 or sep <= min(pi1, pi2))
    comm = (_link(0, split, pi1),) + ((_link(split + 1, horizon, pi2),) if split < horizon else ())
    return Scenario(
        grid=GridMap(np.array(free)),
        agents=(
            Agent("a", cells[picks[0]], cells[goals[0]]),
            Agent("b", cells[picks[1]], cells[goals[1]]),
        ),
        moves=draw(st.sampled_from([4, 8])),
        horizon=horizon,
        separation=sep,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
    )


def _reason_is_a_proof(s: Scenario) -> None:
    reason = quick_infeasibility(s)
    assume(reason is not None)
    exact = dpcopt.solve(s, method="milp", precheck=False)
    assert exact.status not in ("optimal", "feasible"), (reason, exact.paths)


@settings(max_examples=5, deadline=None)
@given(small_scenarios())
def test_every_reason_is_a_proof(s):
    _reason_is_a_proof(s)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(small_scenarios())
def test_every_reason_is_a_proof_thoroughly(s):
    _reason_is_a_proof(s)


# -- memory ---------------------------------------------------------------------
def test_the_estimate_grows_with_cells_horizon_and_agents():
    one = Scenario(grid=GridMap.empty(100, 100), agents=(Agent("a", (0, 0), (99, 99)),))
    big = Scenario(grid=GridMap.empty(200, 100), agents=(Agent("a", (0, 0), (99, 99)),))
    for method in ("independent", "dpc", "milp", "lp", "qp"):
        e1, e2 = estimate_memory(one, method, 100), estimate_memory(big, method, 100)
        assert e2.bytes > e1.bytes and estimate_memory(one, method, 200).bytes > e1.bytes


def test_a_solve_beyond_the_limit_is_refused_naming_the_option():
    s = Scenario(grid=GridMap.empty(2000, 2000), agents=(Agent("a", (0, 0), (1999, 1999)),))
    with pytest.raises(InputError, match=r"memory_limit: .*--memory-limit GB") as info:
        dpcopt.solve(s, method="independent")
    assert f"limit of {DEFAULT_MEMORY_LIMIT_GB:g} GB" in str(info.value)
    with pytest.raises(InputError, match="memory_limit"):
        check_memory(s, "independent", 2499, limit_gb=9.0)
    with pytest.raises(InputError, match="finite number of GB"):
        dpcopt.solve(s, method="independent", memory_limit=-1)


def test_a_raised_limit_lets_a_solve_through():
    s = Scenario(grid=GridMap.empty(30, 30), agents=(Agent("a", (0, 0), (29, 29)),))
    with pytest.raises(InputError, match="memory_limit"):
        dpcopt.solve(s, method="independent", memory_limit=1e-4)
    assert dpcopt.solve(s, method="independent", memory_limit=1.0).status == "optimal"


def test_the_front_door_proves_a_too_short_fixed_horizon_before_any_method():
    s = Scenario(grid=GridMap.empty(6, 1), agents=(Agent("a", (0, 0), (5, 0)),), horizon=3)
    assert preflight(s, "milp") is not None
    r = dpcopt.solve(s, method="milp")
    assert r.status == "infeasible" and "model" not in (r.message or "")
