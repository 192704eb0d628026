"""The continuous validator: hand-made cases, closed forms against sampling, and agreement
with the independent grid validator on grid plans."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dpcopt.continuous import (
    as_trajectory,
    closest_approach,
    segment_touches_box,
    trajectory_energy,
    trajectory_length,
    validate_trajectory,
)
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

CORNER = GridMap.from_rows(["..", ".@"])  # blocked (1, 1): its square is [0.5, 1.5]^2


def one_agent(grid: GridMap, start, goal) -> Scenario:
    return Scenario(grid=grid, agents=(Agent("a", start, goal),))


def rules(check) -> list[str]:
    return [v.rule for v in check.violations]


# -- free space ------------------------------------------------------------


def test_diagonal_through_a_blocked_corner_is_a_violation():
    s = one_agent(CORNER, (0, 1), (1, 0))
    check = validate_trajectory(s, [[[0, 1], [1, 0]]])  # passes exactly (0.5, 0.5)
    assert rules(check) == ["free_space"]
    assert "[1, 1]" in check.violations[0].message


def test_segment_clipping_the_corner_region_is_a_violation():
    s = one_agent(CORNER, (0, 1), (1, 0))
    # x + y = 1.3 crosses the square's corner at (0.65, 0.65).
    assert rules(validate_trajectory(s, [[[0, 1], [0.3, 1.0], [1.0, 0.3], [1, 0]]])) == [
        "free_space"
    ]


def test_segment_passing_just_inside_the_free_corner_is_valid():
    s = one_agent(CORNER, (0, 1), (1, 0))
    # x + y = 0.9 stays below the corner point (0.5, 0.5).
    assert validate_trajectory(s, [[[0, 1], [0.2, 0.7], [0.7, 0.2], [1, 0]]]).valid


def test_waypoint_off_the_map_is_a_violation():
    s = one_agent(GridMap.empty(3, 1), (0, 0), (2, 0))
    assert rules(validate_trajectory(s, [[[0, 0], [1, 0.6], [2, 0]]])) == ["free_space"]
    assert validate_trajectory(s, [[[0, 0], [1, 0.5], [2, 0]]]).valid  # on the map's edge


def test_wrong_endpoints_are_reported():
    s = one_agent(GridMap.empty(3, 1), (0, 0), (2, 0))
    assert rules(validate_trajectory(s, [[[0.1, 0], [2, 0]]])) == ["start"]
    assert rules(validate_trajectory(s, [[[0, 0], [1, 0]]])) == ["goal"]


# -- separation ------------------------------------------------------------


def crossing(check: str, r: float = 1.0) -> Scenario:
    return Scenario(
        grid=GridMap.empty(3, 3),
        agents=(Agent("a", (0, 1), (2, 1)), Agent("b", (1, 0), (1, 2))),
        separation=r,
        separation_check=check,
    )


def test_crossing_at_the_same_time_violates_motion_separation():
    s = crossing("motion")
    check = validate_trajectory(s, [[[0, 1], [2, 1]], [[1, 0], [1, 2]]])
    assert rules(check) == ["separation"] and check.violations[0].value == pytest.approx(0.0)


def test_crossing_one_after_the_other_is_valid():
    s = crossing("motion")
    # a crosses during step 0 while b waits 1 away from the crossing line, then b goes.
    # Closest approach during step 0: b at (1, 0), a passes (1, 1): distance 1.
    a = [[0, 1], [2, 1], [2, 1]]
    b = [[1, 0], [1, 0], [1, 2]]
    check = validate_trajectory(s, [a, b])
    # During step 1 b passes (1, 1) while a sits at (2, 1): distance 1, allowed.
    assert check.valid, check.violations


def test_crossing_between_steps_is_allowed_by_the_steps_rule():
    s = crossing("steps")
    assert validate_trajectory(s, [[[0, 1], [2, 1]], [[1, 0], [1, 2]]]).valid


def test_swap_is_a_violation_under_the_steps_rule():
    s = Scenario(
        grid=GridMap.empty(2, 1),
        agents=(Agent("a", (0, 0), (1, 0)), Agent("b", (1, 0), (0, 0))),
        separation=1.0,
        separation_check="steps",
    )
    assert rules(validate_trajectory(s, [[[0, 0], [1, 0]], [[1, 0], [0, 0]]])) == ["swap"]


def test_following_at_exactly_r_is_valid():
    s = Scenario(
        grid=GridMap.empty(4, 1),
        agents=(Agent("a", (1, 0), (3, 0)), Agent("b", (0, 0), (2, 0))),
        separation=1.0,
    )
    assert validate_trajectory(s, [[[1, 0], [2, 0], [3, 0]], [[0, 0], [1, 0], [2, 0]]]).valid


# -- communication ---------------------------------------------------------


def pair_within(pi: float) -> Scenario:
    return Scenario(
        grid=GridMap.empty(4, 1),
        agents=(Agent("a", (0, 0), (0, 0)), Agent("b", (3, 0), (3, 0))),
        communication=(CommunicationWindow(0, None, ((0, 1),), pi),),
    )


@pytest.mark.parametrize(
    ("offset", "valid"), [(0.0, True), (1e-10, True), (1e-6, False), (0.5, False)]
)
def test_communication_at_and_beyond_pi(offset, valid):
    # a stays at (0, 0); b comes in from 3 to 2 + offset at step 1 and ends at 2.
    # The pair must be within pi = 2 from step 1 on (the start is out of range).
    s = Scenario(
        grid=GridMap.empty(4, 1),
        agents=(Agent("a", (0, 0), (0, 0)), Agent("b", (3, 0), (2, 0))),
        communication=(
            CommunicationWindow(0, 0, (), 2.0),
            CommunicationWindow(1, 2, ((0, 1),), 2.0),
        ),
        horizon=2,
    )
    x = [[[0, 0], [0, 0], [0, 0]], [[3, 0], [2.0 + offset, 0], [2, 0]]]
    check = validate_trajectory(s, x)
    assert check.valid is valid
    if not valid:
        assert rules(check) == ["communication"] and check.violations[0].step == 1


def test_communication_is_checked_only_where_active():
    s = pair_within(2.0)  # starts 3 apart: broken at every step
    check = validate_trajectory(s, [[[0, 0], [0, 0]], [[3, 0], [3, 0]]])
    assert [v.step for v in check.violations] == [0, 1]


# -- closed forms against sampling -----------------------------------------

coord = st.floats(-3, 3, allow_nan=False)
point = st.tuples(coord, coord).map(np.array)


@settings(max_examples=150, deadline=None)
@given(point, point)
def test_closest_approach_matches_dense_sampling(d0, d1):
    s = np.linspace(0, 1, 2001)[:, None]
    sampled = np.linalg.norm(d0 + s * (d1 - d0), axis=1).min()
    exact = float(closest_approach(d0, d1))
    step = float(np.linalg.norm(d1 - d0)) / 2000
    assert exact <= sampled + 1e-12
    assert sampled <= exact + step + 1e-12


@settings(max_examples=150, deadline=None)
@given(point, point, point, st.floats(0.05, 2), st.floats(0.05, 2))
def test_segment_box_test_matches_sampling(p0, p1, corner, w, h):
    lo, hi = corner, corner + np.array([w, h])
    s = np.linspace(0, 1, 4001)[:, None]
    pts = p0 + s * (p1 - p0)
    gap = np.linalg.norm(np.maximum(0, np.maximum(lo - pts, pts - hi)), axis=1).min()
    inside = np.any(np.all((pts > lo + 1e-6) & (pts < hi - 1e-6), axis=1))
    hit = bool(segment_touches_box(p0, p1, lo[None], hi[None])[0])
    if inside:
        assert hit
    if gap > 1e-2:
        assert not hit


def test_length_and_energy():
    x = np.array([[[0, 0], [3, 4], [3, 4]]], dtype=float)
    assert trajectory_length(x) == 5.0 and trajectory_energy(x) == 25.0


def test_malformed_trajectories_raise_value_errors():
    s = one_agent(GridMap.empty(3, 1), (0, 0), (2, 0))
    with pytest.raises(ValueError, match=r"expected a \(1, T \+ 1, 2\)"):
        as_trajectory(s, [[0, 0], [2, 0]])
    with pytest.raises(ValueError, match="finite"):
        as_trajectory(s, [[[0, 0], [math.nan, 0]]])
    with pytest.raises(ValueError, match="missing"):
        as_trajectory(s, {"b": [[0, 0]]})
    assert validate_trajectory(s, {"a": [[0, 0], [2, 0]]}).valid


# -- agreement with the grid validator on grid plans -----------------------

MOVES = {4: [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)]}
MOVES[8] = MOVES[4] + [(1, 1), (1, -1), (-1, 1), (-1, -1)]


@st.composite
def grid_plans(draw):
    w, h = draw(st.integers(3, 5)), draw(st.integers(2, 4))
    free = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    free |= np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    moves = draw(st.sampled_from([4, 8]))
    k = draw(st.integers(1, 3))
    tau = draw(st.integers(1, 4))
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    assume(len(cells) >= k)
    paths = []
    for _ in range(k):
        c = draw(st.sampled_from(cells))
        path = [c]
        for _ in range(tau):
            dx, dy = draw(st.sampled_from(MOVES[moves]))
            nxt = (path[-1][0] + dx, path[-1][1] + dy)
            # Legal cell, not necessarily a legal corner: corner cuts are part of the test.
            path.append(
                nxt if 0 <= nxt[0] < w and 0 <= nxt[1] < h and free[nxt[1], nxt[0]] else path[-1]
            )
        paths.append(path)
    starts = [p[0] for p in paths]
    goals = [p[-1] for p in paths]
    assume(len(set(starts)) == k and len(set(goals)) == k)
    r = draw(st.sampled_from([0.0, 1.0, 1.5]))
    pi = draw(st.sampled_from([None, 1.5, 2.5]))
    comm = () if pi is None or k < 2 or pi < r else (CommunicationWindow(0, None, ((0, 1),), pi),)
    s = Scenario(
        grid=GridMap(free),
        agents=tuple(Agent(f"a{i}", starts[i], goals[i]) for i in range(k)),
        moves=moves,
        horizon=tau,
        separation=r,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
    )
    return s, {f"a{i}": paths[i] for i in range(k)}


@settings(max_examples=120, deadline=None)
@given(grid_plans())
def test_grid_plans_agree_with_the_grid_validator(case):
    from dpcopt.validate import validate_plan

    s, paths = case
    assert validate_trajectory(s, paths).valid == validate_plan(s, paths).valid
