"""The validator against a second checker written independently from SCENARIO.md.

Plans are hand-made (each rule's classic cases) and generated (random walks
with legal and illegal moves, on random maps, under every rule combination).
"""

from __future__ import annotations

import numpy as np
import oracle
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

STEPS8 = [(0, 0), (1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1)]


def _agree(scenario, paths, horizon):
    check = validate_plan(scenario, paths, horizon=horizon)
    problems, cost = oracle.check(scenario, paths, horizon)
    assert (len(check.violations) == 0) == (len(problems) == 0), (check.violations, problems)
    if cost is not None and check.cost is not None:
        assert abs(check.cost - cost) <= 1e-9
    if not problems:
        assert check.cost is not None and abs(check.cost - cost) <= 1e-9
    return check, problems


@st.composite
def plans(draw):
    w, h = draw(st.integers(2, 6)), draw(st.integers(2, 6))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    free = rng.random((h, w)) < 0.8
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    k = draw(st.integers(1, min(4, len(cells)))) if cells else 0
    if k == 0:
        free[0, 0] = True
        cells, k = [(0, 0)], 1
    horizon = draw(st.integers(0, 7))
    moves = draw(st.sampled_from([4, 8]))
    starts = [cells[i] for i in rng.choice(len(cells), size=k, replace=False)]
    sloppy = draw(st.floats(0, 0.3))
    paths = {}
    for i, s in enumerate(starts):
        p = [s]
        for _ in range(horizon):
            x, y = p[-1]
            if rng.random() < sloppy:  # anything within two cells, legal or not
                nxt = (int(x + rng.integers(-2, 3)), int(y + rng.integers(-2, 3)))
            else:
                dx, dy = STEPS8[rng.integers(0, 5 if moves == 4 else 9)]
                nxt = (
                    (x + dx, y + dy)
                    if (0 <= x + dx < w and 0 <= y + dy < h and free[y + dy, x + dx])
                    else (x, y)
                )
            p.append(nxt)
        paths[f"a{i}"] = p
    goals = {n: p[-1] for n, p in paths.items()}
    # Goals must be distinct free cells for a valid scenario; relabel clashes.
    used, agents = set(), []
    for i, n in enumerate(paths):
        g = (
            goals[n]
            if (
                goals[n] not in used
                and 0 <= goals[n][0] < w
                and 0 <= goals[n][1] < h
                and free[goals[n][1], goals[n][0]]
            )
            else next(c for c in cells if c not in used)
        )
        used.add(g)
        agents.append(Agent(n, starts[i], g))
    pairs = tuple((a, b) for a in range(k) for b in range(a + 1, k))
    sep = draw(st.sampled_from([0.0, 0.5, 1.0, 1.2, 1.5]))
    comm = ()
    if draw(st.booleans()) and pairs:
        d = draw(st.sampled_from([1.5, 2.0, 3.0]))
        if sep <= d:
            comm = (CommunicationWindow(0, None, pairs[: draw(st.integers(1, len(pairs)))], d),)
    s = Scenario(
        grid=GridMap(free),
        agents=tuple(agents),
        moves=moves,
        cost=draw(st.sampled_from(["distance", "time"])),
        separation=sep,
        separation_check=draw(st.sampled_from(["motion", "steps"])),
        communication=comm,
    )
    return s, paths, horizon


@settings(max_examples=300, deadline=None)
@given(plans())
def test_generated_plans_agree(case):
    _agree(*case)


OPEN = ["....", "....", "...."]


@pytest.mark.parametrize(
    ("a", "b", "check", "valid"),
    [
        ([(0, 0), (1, 0)], [(1, 0), (0, 0)], "motion", False),  # swap
        ([(0, 0), (1, 0)], [(1, 0), (0, 0)], "steps", False),  # swap is forbidden by steps too
        ([(0, 0), (1, 1)], [(1, 0), (0, 1)], "motion", False),  # crossing diagonals
        ([(0, 0), (1, 1)], [(1, 0), (0, 1)], "steps", True),  # steps only looks at the steps
        ([(0, 0), (1, 0), (2, 0)], [(1, 0), (2, 0), (3, 0)], "motion", True),  # following in a line
        ([(1, 0), (1, 1)], [(0, 0), (1, 0)], "motion", False),  # turning a corner right behind
        ([(1, 0), (1, 1)], [(0, 0), (1, 0)], "steps", True),  # allowed under the MAPF rule
        ([(0, 0), (1, 0), (2, 0)], [(2, 0), (1, 0), (1, 1)], "steps", False),  # meeting in a cell
    ],
)
def test_classic_cases(a, b, check, valid):
    s = Scenario(
        grid=GridMap.from_rows(OPEN),
        agents=(Agent("a", a[0], a[-1]), Agent("b", b[0], b[-1])),
        separation=1.0,
        separation_check=check,
    )
    result, problems = _agree(s, {"a": a, "b": b}, len(a) - 1)
    assert result.valid == valid and (not problems) == valid
