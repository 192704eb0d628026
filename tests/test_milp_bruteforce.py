"""The MILP optimum against a brute force over every joint plan, on tiny maps.

The brute force is written from SCENARIO.md alone (moves, corners, both
separation rules, communication, both cost rules): it enumerates every path
of every agent, checks every pair of paths, and minimises over the joint
plans. It shares nothing with ``formulations``. The MILP's plan is also
checked by the project's validator (the front door runs it).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dpcopt
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

ORTHO = [(1, 0), (0, 1), (-1, 0), (0, -1)]
DIAG = [(1, 1), (-1, 1), (-1, -1), (1, -1)]


def _steps(grid: GridMap, moves: int, cell):
    x, y = cell
    yield cell
    for dx, dy in ORTHO + (DIAG if moves == 8 else []):
        nxt = (x + dx, y + dy)
        if not grid.is_free(nxt):
            continue
        if dx and dy and not (grid.is_free((x + dx, y)) and grid.is_free((x, y + dy))):
            continue
        yield nxt


def all_paths(grid: GridMap, moves: int, start, goal, horizon: int) -> np.ndarray:
    """Every path of ``horizon`` steps from ``start`` to ``goal``: ``(n, horizon + 1, 2)``."""
    paths = [[tuple(start)]]
    for _ in range(horizon):
        paths = [p + [c] for p in paths for c in _steps(grid, moves, p[-1])]
    done = [p for p in paths if p[-1] == tuple(goal)]
    return np.array(done, dtype=float).reshape(len(done), horizon + 1, 2)


def path_costs(paths: np.ndarray, goal, rule: str) -> np.ndarray:
    if rule == "distance":
        return np.linalg.norm(np.diff(paths, axis=1), axis=2).sum(axis=1)
    away = np.any(paths != np.asarray(goal, dtype=float), axis=2)  # (n, tau + 1)
    last = np.where(away.any(axis=1), away.shape[1] - np.argmax(away[:, ::-1], axis=1), 0)
    return last.astype(float)


def pair_ok(s: Scenario, a: np.ndarray, b: np.ndarray, k: int, l: int, horizon: int) -> np.ndarray:
    """``(len(a), len(b))``: may agent ``k`` take path ``i`` while ``l`` takes path ``j``?"""
    pa, pb = a[:, None], b[None, :]  # (na, 1, T+1, 2), (1, nb, T+1, 2)
    ok = np.ones((len(a), len(b)), dtype=bool)
    r = s.separation
    if r > 0:
        rel = pa - pb
        dist = np.linalg.norm(rel, axis=-1)
        ok &= ~(dist < r - 1e-9).any(axis=-1)
        if s.separation_check == "motion" and horizon > 0:
            p, q = rel[..., :-1, :], rel[..., 1:, :] - rel[..., :-1, :]
            qq = (q * q).sum(-1)
            sstar = np.clip(-(p * q).sum(-1) / np.where(qq > 0, qq, 1), 0, 1)
            closest = np.linalg.norm(p + sstar[..., None] * q, axis=-1)
            ok &= ~(closest < r - 1e-9).any(axis=-1)
        elif horizon > 0:
            swap = (pa[..., :-1, :] == pb[..., 1:, :]).all(-1) & (
                pa[..., 1:, :] == pb[..., :-1, :]
            ).all(-1)
            ok &= ~swap.any(axis=-1)
    limits = s.communication_limits(horizon)[:, k, l]
    if np.isfinite(limits).any():
        dist = np.linalg.norm(pa - pb, axis=-1)
        ok &= ~(dist > limits + 1e-9).any(axis=-1)
    return ok


def brute_force(s: Scenario) -> float:
    """The optimal cost over all joint plans (``inf`` if none is valid)."""
    tau = s.horizon
    sets = [all_paths(s.grid, s.moves, a.start, a.goal, tau) for a in s.agents]
    if any(len(p) == 0 for p in sets):
        return math.inf
    costs = [path_costs(p, a.goal, s.cost) for p, a in zip(sets, s.agents)]
    k = len(sets)
    ok = {
        (i, j): pair_ok(s, sets[i], sets[j], i, j, tau)
        for i, j in itertools.combinations(range(k), 2)
    }
    if k == 2:
        total = costs[0][:, None] + costs[1][None, :]
        total = np.where(ok[0, 1], total, np.inf)
    else:
        total = costs[0][:, None, None] + costs[1][None, :, None] + costs[2][None, None, :]
        valid = ok[0, 1][:, :, None] & ok[0, 2][:, None, :] & ok[1, 2][None, :, :]
        total = np.where(valid, total, np.inf)
    return float(total.min())


def _comm(pairs, distance, windows=None):
    if windows is None:
        return (CommunicationWindow(0, None, tuple(pairs), distance),)
    return tuple(CommunicationWindow(a, b, tuple(p), d) for a, b, p, d in windows)


MAP_A = GridMap.from_rows(["...", ".@.", "..."])
MAP_B = GridMap.from_rows(["....", "...."])
MAP_C = GridMap.from_rows(["@.@", "..."])
MAP_D = GridMap.empty(3, 3)

# name -> (scenario keywords, agents, whether the constraints raise the cost)
CASES = {
    "free-8-distance": (
        dict(grid=MAP_A, moves=8, cost="distance", horizon=4),
        [((0, 0), (2, 2)), ((2, 2), (0, 0))],
        False,
    ),
    "free-4-time": (
        dict(grid=MAP_B, moves=4, cost="time", horizon=4),
        [((0, 0), (3, 0)), ((3, 0), (0, 0))],
        False,
    ),
    "motion-8-distance": (
        dict(grid=MAP_B, moves=8, cost="distance", horizon=4, separation=1.0),
        [((2, 0), (0, 1)), ((1, 1), (2, 0))],
        True,
    ),
    "motion-8-distance-3-agents": (
        dict(grid=MAP_D, moves=8, cost="distance", horizon=3, separation=1.0),
        [((0, 1), (2, 0)), ((0, 0), (0, 2)), ((1, 1), (2, 1))],
        True,
    ),
    "motion-8-time": (
        dict(grid=MAP_B, moves=8, cost="time", horizon=4, separation=1.0),
        [((1, 1), (3, 0)), ((2, 0), (2, 0))],
        True,
    ),
    "motion-wide-8": (
        dict(grid=MAP_D, moves=8, cost="distance", horizon=4, separation=1.5),
        [((2, 0), (2, 0)), ((2, 2), (0, 0))],
        True,
    ),
    "steps-4-time": (
        dict(grid=MAP_B, moves=4, cost="time", horizon=5, separation=1.0, separation_check="steps"),
        [((2, 0), (2, 1)), ((3, 1), (0, 1))],
        True,
    ),
    "steps-8-distance": (
        dict(
            grid=MAP_B,
            moves=8,
            cost="distance",
            horizon=4,
            separation=1.0,
            separation_check="steps",
        ),
        [((0, 1), (2, 1)), ((3, 1), (1, 1))],
        True,
    ),
    "comm-8-distance": (
        dict(grid=MAP_B, moves=8, cost="distance", horizon=4, communication=_comm([(0, 1)], 1.5)),
        [((0, 0), (3, 1)), ((0, 1), (3, 0))],
        False,
    ),
    "comm-motion-4-time": (
        dict(
            grid=MAP_B,
            moves=4,
            cost="time",
            horizon=5,
            separation=1.0,
            communication=_comm([(0, 1)], 2.0),
        ),
        [((3, 1), (1, 0)), ((3, 0), (0, 1))],
        True,
    ),
    "comm-8-time-3-agents": (
        dict(
            grid=MAP_D,
            moves=8,
            cost="time",
            horizon=3,
            separation=1.0,
            communication=_comm([(0, 1), (1, 2)], 1.5),
        ),
        [((0, 2), (1, 1)), ((1, 1), (2, 1)), ((2, 1), (1, 2))],
        True,
    ),
    "schedule-8-distance": (
        dict(
            grid=MAP_B,
            moves=8,
            cost="distance",
            horizon=4,
            separation=1.0,
            communication=_comm(None, None, [(0, 1, [(0, 1)], 1.0), (2, 4, [(0, 1)], 3.0)]),
        ),
        [((1, 1), (1, 0)), ((2, 1), (0, 0))],
        True,
    ),
    # The pocket: agent a0 starts on its goal and must leave it to let a1 through.
    "leave-goal-4-time": (
        dict(grid=MAP_C, moves=4, cost="time", horizon=4, separation=1.0, separation_check="steps"),
        [((1, 1), (1, 1)), ((0, 1), (2, 1))],
        True,
    ),
}


def _scenario(name: str, constrained: bool = True) -> Scenario:
    kwargs, agents, _ = CASES[name]
    if not constrained:
        kwargs = {**kwargs, "separation": 0.0, "communication": ()}
    return Scenario(agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(agents)), **kwargs)


def _check(s: Scenario, **options) -> None:
    want = brute_force(s)
    r = dpcopt.solve(s, method="milp", **options)
    if math.isinf(want):
        assert r.status == "infeasible", r.message
        return
    assert r.status == "optimal", r.message
    assert not r.violations
    assert r.cost == pytest.approx(want, abs=1e-6)
    assert r.lower_bound == pytest.approx(want, abs=1e-6)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("joint", [True, False])
def test_milp_matches_brute_force(name, joint):
    s = _scenario(name)
    if CASES[name][2]:  # the case is only worth its name if its constraints change the optimum
        assert brute_force(s) > brute_force(_scenario(name, constrained=False))
    _check(s, joint=joint)


@pytest.mark.parametrize(
    "name", ["motion-8-distance-3-agents", "steps-8-distance", "schedule-8-distance"]
)
def test_direct_strategy_matches_brute_force(name):
    _check(_scenario(name), strategy="direct")


@pytest.mark.parametrize(
    "limits",
    [
        {"MAX_SPLIT": 0},  # pair bounds first, then allocations filtered by them
        {"MAX_SPLIT": 0, "MAX_SPLIT_PAIRED": 0},  # whole-level models only
        {"MAX_SPLIT_LEVELS": 0},  # whole-level models only, without pair models (2 agents)
    ],
)
@pytest.mark.parametrize(
    "name",
    ["motion-8-distance-3-agents", "comm-8-time-3-agents", "steps-4-time", "schedule-8-distance"],
)
def test_every_branch_of_the_budget_search_matches_brute_force(monkeypatch, name, limits):
    import formulations.search as search

    for key, value in limits.items():
        monkeypatch.setattr(search, key, value)
    _check(_scenario(name), joint=False)  # the joint searches would settle it first


def test_leaving_the_goal_is_charged():
    """a starts on its goal, steps into the pocket for b and comes back: 2 + 2, not 1 + 2."""
    s = _scenario("leave-goal-4-time")
    assert brute_force(s) == 4.0
    r = dpcopt.solve(s, method="milp")
    assert r.cost == 4.0 and r.status == "optimal"


@st.composite
def tiny_scenarios(draw):
    moves = draw(st.sampled_from([4, 8]))
    rule = draw(st.sampled_from(["distance", "time"]))
    width, height = draw(st.sampled_from([(3, 2), (4, 2), (3, 3)]))
    cells = [(x, y) for x in range(width) for y in range(height)]
    k = draw(st.sampled_from([2, 2, 3] if width * height <= 8 else [2]))
    starts = draw(st.permutations(cells))[:k]
    if draw(st.booleans()):  # agents trading places: the constraints usually bite
        goals = starts[1:] + starts[:1]
    else:
        goals = draw(st.permutations(cells))[:k]
    sep = draw(st.sampled_from([0.0, 1.0, 1.0, 1.5]))
    check = draw(st.sampled_from(["motion", "steps"]))
    comm = ()
    if draw(st.booleans()):
        # in range at both ends, so that the middle decides
        ends = max(math.dist(starts[0], starts[1]), math.dist(goals[0], goals[1]))
        comm = _comm([(0, 1)], max(ends, sep, draw(st.sampled_from([1.0, 1.5, 2.0]))))
    horizon = draw(st.integers(2, 4 if k == 2 else 3))
    return Scenario(
        grid=GridMap.empty(width, height),
        agents=tuple(Agent(f"a{i}", s, g) for i, (s, g) in enumerate(zip(starts, goals))),
        moves=moves,
        cost=rule,
        horizon=horizon,
        separation=sep,
        separation_check=check,
        communication=comm,
    )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios())
def test_milp_matches_brute_force_on_random_tiny_scenarios(s):
    _check(s)
    _check(s, joint=False)
