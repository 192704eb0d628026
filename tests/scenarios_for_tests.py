"""Random scenarios shared by the property tests (imported as ``from scenarios_for_tests import ...``)."""

from __future__ import annotations

import numpy as np

from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario


def random_scenario(
    seed: int,
    *,
    width: tuple[int, int] = (4, 6),
    height: tuple[int, int] = (3, 5),
    blocked: float = 0.15,
    agents: tuple[int, int] = (2, 3),
    linked: float = 0.6,
    ranges: tuple[float, ...] = (2.0, 3.0, 4.5),
    all_pairs: bool = True,
    costs: tuple[str, ...] | None = ("distance", "time"),
) -> Scenario | None:
    """A small random scenario, or None when the draw leaves too few free cells.

    ``width``, ``height`` and ``agents`` are inclusive ranges; ``blocked`` is the
    chance a cell is blocked; with probability ``linked`` (and two agents or more)
    one window over the whole plan links all pairs (``all_pairs``) or agents 0
    and 1 at a range drawn from ``ranges``; ``costs``: the rules to draw from
    (None: the default rule, nothing drawn).
    """
    rng = np.random.default_rng(seed)
    w = int(rng.integers(width[0], width[1] + 1))
    h = int(rng.integers(height[0], height[1] + 1))
    free = rng.random((h, w)) >= blocked
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    k = int(rng.integers(agents[0], agents[1] + 1))
    if len(cells) < 2 * k:
        return None
    starts = [cells[i] for i in rng.permutation(len(cells))[:k]]
    goals = [cells[i] for i in rng.permutation(len(cells))[:k]]
    separation = float(rng.choice([0.0, 1.0]))
    comm = ()
    if k > 1 and rng.random() < linked:
        pairs = tuple((a, b) for a in range(k) for b in range(a + 1, k)) if all_pairs else ((0, 1),)
        comm = (CommunicationWindow(0, None, pairs, float(rng.choice(ranges))),)
    moves = int(rng.choice([4, 8]))
    rule = {} if costs is None else {"cost": str(rng.choice(costs))}
    return Scenario(
        grid=GridMap(free),
        agents=tuple(Agent(f"a{i}", starts[i], goals[i]) for i in range(k)),
        moves=moves,
        separation=separation,
        separation_check=str(rng.choice(["motion", "steps"])),
        communication=comm,
        **rule,
    )
