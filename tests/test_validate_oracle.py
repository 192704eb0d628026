"""The vectorised validator against a brute-force reading of SCENARIO.md on random plans.

The reference below loops over agents, pairs and steps in plain Python and
finds the closest approach along motion by dense sampling instead of the
closed form: on integer cells the squared closest approach is c^2 / m with
m = |d1 - d0|^2 <= 32, so it never lies within the sampling error of r
unless it equals r.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

SAMPLES = np.linspace(0.0, 1.0, 4001)
N4 = {(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)}
N8 = N4 | {(1, 1), (1, -1), (-1, 1), (-1, -1)}


def reference(s: Scenario, paths: list[list[tuple[int, int]]], tau: int) -> set[tuple]:
    free = s.grid.free
    h, w = free.shape
    names = s.agent_names
    found = set()
    for a, p in zip(s.agents, paths, strict=True):
        me = (a.name,)
        if p[0] != a.start:
            found.add(("start", me, 0))
        if p[-1] != a.goal:
            found.add(("goal", me, tau))
        for t, (x, y) in enumerate(p):
            if not (0 <= x < w and 0 <= y < h):
                found.add(("off_map", me, t))
            elif not free[y][x]:
                found.add(("blocked", me, t))
        for t in range(tau):
            (x0, y0), (x1, y1) = p[t], p[t + 1]
            dx, dy = x1 - x0, y1 - y0
            if (dx, dy) not in (N4 if s.moves == 4 else N8):
                found.add(("move", me, t))
            elif abs(dx) == 1 and abs(dy) == 1:
                on_map = all(0 <= x < w and 0 <= y < h for x, y in (p[t], p[t + 1]))
                if on_map and (not free[y0][x0 + dx] or not free[y0 + dy][x0]):
                    found.add(("corner", me, t))
    r = s.separation
    for k in range(len(paths)):
        for l in range(k + 1, len(paths)):
            pair = (names[k], names[l])
            pk, pl = paths[k], paths[l]
            if r > 0 and (s.separation_check == "steps" or tau == 0):
                for t in range(tau + 1):
                    if math.dist(pk[t], pl[t]) < r:
                        found.add(("separation", pair, t))
                    if t < tau and pk[t] == pl[t + 1] and pl[t] == pk[t + 1] and pk[t] != pl[t]:
                        found.add(("swap", pair, t))
            elif r > 0:
                for t in range(tau):
                    d0 = np.subtract(pk[t], pl[t])
                    d1 = np.subtract(pk[t + 1], pl[t + 1])
                    along = d0[None, :] + SAMPLES[:, None] * (d1 - d0)[None, :]
                    if np.min(np.hypot(along[:, 0], along[:, 1])) < r - 1e-6:
                        found.add(("separation", pair, t))
    windows = s.communication
    for i, win in enumerate(windows):
        last = tau if win.last is None or i == len(windows) - 1 else win.last
        for t in range(win.first, min(last, tau) + 1):
            for k, l in win.pairs:
                if math.dist(paths[k][t], paths[l][t]) > win.distance + 1e-9:
                    found.add(("communication", (names[k], names[l]), t))
    return found


def _sign(v: int) -> int:
    return (v > 0) - (v < 0)


@st.composite
def cases(draw):
    w, h = draw(st.integers(2, 4)), draw(st.integers(1, 4))  # h = 1: corridors, many swaps
    cells = [(x, y) for y in range(h) for x in range(w)]
    blocked = set(draw(st.lists(st.sampled_from(cells), max_size=len(cells) // 3)))
    free_cells = [c for c in cells if c not in blocked]
    k = draw(st.integers(min(2, len(free_cells)), min(4, len(free_cells))))
    starts = draw(st.permutations(free_cells))[:k]
    goals = draw(st.permutations(free_cells))[:k]
    tau = draw(st.integers(0, 6))
    step = (
        st.tuples(st.integers(-2, 2), st.integers(-2, 2))
        if draw(st.booleans())
        else st.sampled_from(sorted(N8))
    )
    # Heading for the goal most of the time brings agents head-on (swaps, crossings,
    # corners taken behind one another); random steps bring illegal moves and off-map cells.
    heading = draw(st.floats(0.0, 1.0))
    paths = []
    for start, goal in zip(starts, goals, strict=True):
        p = [start if draw(st.sampled_from([True] * 5 + [False])) else draw(st.sampled_from(cells))]
        for _ in range(tau):
            x, y = p[-1]
            if draw(st.floats(0.0, 1.0)) < heading:
                dx, dy = _sign(goal[0] - x), _sign(goal[1] - y)
                if dx and dy and draw(st.booleans()):
                    dx, dy = (dx, 0) if draw(st.booleans()) else (0, dy)
            else:
                dx, dy = draw(step)
            p.append((x + dx, y + dy))
        paths.append(p)
    if k >= 2 and tau >= 1 and draw(st.booleans()):  # make agents 0 and 1 trade cells at t
        t = draw(st.integers(0, tau - 1))
        paths[1][t], paths[1][t + 1] = paths[0][t + 1], paths[0][t]
    pairs = [(a, b) for a in range(k) for b in range(a + 1, k)]
    r = draw(st.sampled_from([1.0, 1.0, 1.5, 2.0, 0.0]))
    comm = ()
    if pairs and draw(st.booleans()):
        d = draw(st.sampled_from([2.0, 2.5, 3.0]))
        if tau >= 1 and draw(st.booleans()):
            cut = draw(st.integers(0, tau - 1))
            comm = (
                CommunicationWindow(
                    0,
                    cut,
                    tuple(draw(st.lists(st.sampled_from(pairs), min_size=1, unique=True))),
                    d,
                ),
                CommunicationWindow(cut + 1, tau, tuple(pairs), draw(st.sampled_from([2.0, 4.0]))),
            )
        else:
            comm = (CommunicationWindow(0, None, tuple(pairs), d),)
    s = Scenario(
        grid=GridMap(np.array([[(x, y) not in blocked for x in range(w)] for y in range(h)])),
        agents=tuple(
            Agent(f"v{i}", st_, g) for i, (st_, g) in enumerate(zip(starts, goals, strict=True))
        ),
        moves=draw(st.sampled_from([4, 8])),
        horizon=tau,
        separation=r,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
    )
    return s, paths


@settings(max_examples=150, deadline=None)
@given(cases())
def test_validator_finds_exactly_what_the_reference_finds(case):
    s, paths = case
    check = validate_plan(s, {a.name: p for a, p in zip(s.agents, paths, strict=True)})
    got = {(v.kind, v.agents, v.step) for v in check.violations}
    assert len(got) == len(check.violations)  # one violation per agent (or pair) per step and kind
    assert got == reference(s, paths, s.horizon)
    assert check.valid == (not got)
    for v in check.violations:
        if v.kind in ("separation", "communication"):
            assert (v.value < v.bound) if v.kind == "separation" else (v.value > v.bound)
    expected = sum(math.dist(p[t], p[t + 1]) for p in paths for t in range(len(p) - 1))
    assert abs(check.cost_distance - expected) <= 1e-9


@st.composite
def corridors(draw):
    """Agents shuffling along one row: swaps, shared cells and following, under both rules."""
    w = draw(st.integers(2, 5))
    k = draw(st.integers(2, min(3, w)))
    starts = draw(st.permutations(range(w)))[:k]
    goals = draw(st.permutations(range(w)))[:k]
    tau = draw(st.integers(1, 5))
    paths = []
    for x0 in starts:
        p = [(x0, 0)]
        for _ in range(tau):
            p.append((min(w - 1, max(0, p[-1][0] + draw(st.sampled_from([1, -1, 0])))), 0))
        paths.append(p)
    s = Scenario(
        grid=GridMap.empty(w, 1),
        agents=tuple(
            Agent(f"v{i}", (x, 0), (g, 0))
            for i, (x, g) in enumerate(zip(starts, goals, strict=True))
        ),
        moves=4,
        horizon=tau,
        separation=draw(st.sampled_from([1.0, 1.5, 2.0])),
        separation_check=draw(st.sampled_from(["steps", "motion"])),
    )
    return s, paths


@settings(max_examples=100, deadline=None)
@given(corridors())
def test_pairwise_rules_match_the_reference_in_corridors(case):
    s, paths = case
    check = validate_plan(s, [list(map(list, p)) for p in paths])
    assert {(v.kind, v.agents, v.step) for v in check.violations} == reference(s, paths, s.horizon)
