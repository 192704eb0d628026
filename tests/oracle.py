"""A second plan checker, written from SCENARIO.md alone, in plain Python.

It shares nothing with ``dpcopt.validate``: exact rational arithmetic
(:class:`fractions.Fraction`) instead of floating point where it can, one loop
per rule, no numpy. Tests use it to re-check the project's validator.
"""

from __future__ import annotations

import math
from fractions import Fraction


def _free(rows_free, x, y):
    return 0 <= y < len(rows_free) and 0 <= x < len(rows_free[0]) and rows_free[y][x]


def _min_sq_distance_along_motion(a0, a1, b0, b1) -> Fraction:
    """Exact min over s in [0, 1] of |(a0 - b0) + s ((a1 - a0) - (b1 - b0))|^2."""
    d0 = (Fraction(a0[0] - b0[0]), Fraction(a0[1] - b0[1]))
    dd = (Fraction((a1[0] - a0[0]) - (b1[0] - b0[0])), Fraction((a1[1] - a0[1]) - (b1[1] - b0[1])))
    aa = dd[0] ** 2 + dd[1] ** 2
    candidates = [Fraction(0), Fraction(1)]
    if aa:
        s = -(d0[0] * dd[0] + d0[1] * dd[1]) / aa
        if 0 < s < 1:
            candidates.append(s)
    return min((d0[0] + s * dd[0]) ** 2 + (d0[1] + s * dd[1]) ** 2 for s in candidates)


def check(scenario, paths: dict, horizon: int) -> tuple[set, float | None]:
    """Return (set of (kind, agents, step) problems, cost by the scenario's rule or None)."""
    free = [[bool(v) for v in row] for row in scenario.grid.free.tolist()]
    names = [a.name for a in scenario.agents]
    problems = set()
    if set(paths) != set(names):
        return {("agents", tuple(sorted(set(paths) ^ set(names))), None)}, None
    cells = {}
    for a in scenario.agents:
        p = [tuple(c) for c in paths[a.name]]
        if len(p) != horizon + 1:
            problems.add(("length", (a.name,), None))
            continue
        cells[a.name] = p
        if p[0] != tuple(a.start):
            problems.add(("start", (a.name,), 0))
        if p[-1] != tuple(a.goal):
            problems.add(("goal", (a.name,), horizon))
        for t, (x, y) in enumerate(p):
            if not _free(free, x, y):
                problems.add(("cell", (a.name,), t))
        for t in range(horizon):
            (x0, y0), (x1, y1) = p[t], p[t + 1]
            dx, dy = x1 - x0, y1 - y0
            if max(abs(dx), abs(dy)) > 1 or (scenario.moves == 4 and abs(dx) + abs(dy) > 1):
                problems.add(("move", (a.name,), t))
            elif dx and dy and not (_free(free, x0 + dx, y0) and _free(free, x0, y0 + dy)):
                problems.add(("corner", (a.name,), t))
    if problems:
        return problems, None
    r = Fraction(scenario.separation)
    for i, ka in enumerate(names):
        for kb in names[i + 1 :]:
            pa, pb = cells[ka], cells[kb]
            if r > 0 and scenario.separation_check == "motion":
                # The motion covers every instant, the steps included (also a plan of one step).
                if horizon == 0 and (pa[0][0] - pb[0][0]) ** 2 + (pa[0][1] - pb[0][1]) ** 2 < r * r:
                    problems.add(("separation", (ka, kb), 0))
                for t in range(horizon):
                    if _min_sq_distance_along_motion(
                        pa[t], pa[t + 1], pb[t], pb[t + 1]
                    ) < r * r - Fraction(1, 10**9):
                        problems.add(("separation", (ka, kb), t))
            elif r > 0:
                for t in range(horizon + 1):
                    d2 = (pa[t][0] - pb[t][0]) ** 2 + (pa[t][1] - pb[t][1]) ** 2
                    if d2 < r * r - Fraction(1, 10**9):
                        problems.add(("separation", (ka, kb), t))
                for t in range(horizon):
                    if pa[t] == pb[t + 1] and pb[t] == pa[t + 1] and pa[t] != pa[t + 1]:
                        problems.add(("swap", (ka, kb), t))
    for t in range(horizon + 1):
        for w_index, w in enumerate(scenario.communication):
            # A schedule's last window stays active when the plan runs past its end.
            open_ended = w.last is None or w_index == len(scenario.communication) - 1
            if t < w.first or (not open_ended and t > w.last):
                continue
            for k, l in w.pairs:
                pa, pb = cells[names[k]][t], cells[names[l]][t]
                if math.dist(pa, pb) > w.distance + 1e-9:
                    problems.add(("communication", (names[k], names[l]), t))
    if scenario.cost == "distance":
        cost = sum(math.dist(p[t], p[t + 1]) for p in cells.values() for t in range(horizon))
    else:
        cost = 0
        for a in scenario.agents:
            p = cells[a.name]
            arrive = horizon
            while arrive > 0 and p[arrive - 1] == tuple(a.goal):
                arrive -= 1
            cost += arrive
    return problems, float(cost)
