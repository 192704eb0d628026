"""Separation conflicts as cliques: which cells and which moves exclude each other.

Two agents *conflict* when the contract's separation rule (SCENARIO.md, rule 3)
forbids them to be where they are at the same step:

- at a step (both rules): two cells closer than ``r``;
- during a step, ``motion``: two moves whose simultaneous straight-line motions
  come closer than ``r``; ``steps``: a conflict at either end, or a swap.

A set of items that pairwise conflict (a *clique*) admits at most one agent in
total, and one agent uses at most one cell and one move per step, so
``sum over agents and clique members <= 1`` is a valid row for every plan. One
such row replaces a quadratic number of pairwise rows and is tighter in the LP
relaxation. Conflicts are invariant under translation, so cliques are found
once as *templates* (offsets from an anchor) and translated over the map; a
template member that falls off the map or on an illegal move is dropped (a
subset of a clique is a clique).

Move conflicts that are already conflicts at an end (``t`` or ``t + 1``) are
excluded by the cell rows; a move template is seeded only by a *pure* pair
(a conflict during the step alone: swaps, crossing diagonals, cutting behind
a turning agent...) and then greedily grown with any conflicting move.

Examples
--------
>>> [sorted(c) for c in cell_templates(1.0)]
[[(0, 0)]]
>>> [sorted(c) for c in cell_templates(1.5)]
[[(0, 0), (0, 1), (1, 0), (1, 1)]]
>>> swap = move_templates(4, 1.0, "steps")
>>> len(swap), all(len(c) == 3 for c in swap)
(2, True)
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from dpcopt.graph import MOVE_OFFSETS, GridGraph

__all__ = [
    "TOLERANCE",
    "cell_templates",
    "move_templates",
    "segment_distance",
    "cell_clique_rows",
    "move_clique_rows",
]

TOLERANCE = 1e-9
"""The contract's tolerance: a distance below ``r - TOLERANCE`` is a violation."""

CellTemplate = frozenset[tuple[int, int]]
MoveTemplate = frozenset[tuple[int, int, int]]  # (dx, dy, move)


def segment_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``min over s in [0, 1] of |p + s q|`` for stacked 2-vectors ``(..., 2)``.

    ``p`` is the relative position at the start of a step and ``q`` the
    relative displacement over it: the closest approach of two agents moving
    in straight lines at constant speed.

    Parameters
    ----------
    p : numpy.ndarray
        Relative positions, shape ``(..., 2)``, in cell units.
    q : numpy.ndarray
        Relative displacements over the step, shape ``(..., 2)`` (broadcast with ``p``).

    Returns
    -------
    numpy.ndarray
        The closest distances, shape ``(...)`` (``|p|`` where ``q`` is zero).

    Examples
    --------
    >>> float(segment_distance(np.array([1.0, 0.0]), np.array([-2.0, 0.0])))
    0.0
    >>> round(float(segment_distance(np.array([1.0, 0.0]), np.array([-1.0, 1.0]))), 6)
    0.707107
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    qq = (q * q).sum(axis=-1)
    safe = np.where(qq > 0, qq, 1.0)
    s = np.clip(-(p * q).sum(axis=-1) / safe, 0.0, 1.0)
    s = np.where(qq > 0, s, 0.0)
    return np.linalg.norm(p + s[..., None] * q, axis=-1)


def _too_close(d: np.ndarray, r: float) -> np.ndarray:
    return d < r - TOLERANCE


def _box(radius: int) -> np.ndarray:
    g = np.arange(-radius, radius + 1)
    dx, dy = np.meshgrid(g, g, indexing="ij")
    return np.stack([dx.ravel(), dy.ravel()], axis=1)


def _greedy_clique(seed: list[int], conflict: np.ndarray, order: np.ndarray) -> list[int]:
    members = list(seed)
    ok = conflict[members].all(axis=0)
    ok[members] = False
    for i in order:
        if ok[i]:
            members.append(int(i))
            ok &= conflict[i]
            ok[i] = False
    return members


def _normalise(items: list[tuple[int, ...]]) -> frozenset:
    """Translate a template so that its smallest member sits at offset (0, 0)."""
    first = min(items)
    dx, dy = first[0], first[1]
    return frozenset((it[0] - dx, it[1] - dy, *it[2:]) for it in items)


@lru_cache(maxsize=32)
def cell_templates(r: float) -> tuple[CellTemplate, ...]:
    """Cliques of cells pairwise closer than ``r``, covering every such pair.

    Empty for ``r = 0`` (no separation); ``{(0, 0)}`` alone when only a shared
    cell is a conflict (``r <= 1``).

    Parameters
    ----------
    r : float
        The separation distance, in cell units.

    Returns
    -------
    tuple of frozenset
        Templates: sets of cell offsets ``(dx, dy)``, each translated so that its
        smallest member is ``(0, 0)``.

    Examples
    --------
    >>> [sorted(c) for c in cell_templates(1.5)]
    [[(0, 0), (0, 1), (1, 0), (1, 1)]]
    >>> cell_templates(0.0)
    ()
    """
    if r <= 0:
        return ()
    offsets = _box(math.ceil(r))
    close = _too_close(np.linalg.norm(offsets[:, None] - offsets[None], axis=-1), r)
    origin = int(np.flatnonzero((offsets == 0).all(axis=1))[0])
    order = np.argsort(np.linalg.norm(offsets, axis=1), kind="stable")
    seeds = [j for j in np.flatnonzero(close[origin]) if j != origin]
    found: dict[CellTemplate, None] = {}
    for j in seeds:
        clique = _greedy_clique([origin, int(j)], close, order)
        found[_normalise([tuple(int(v) for v in offsets[i]) for i in clique])] = None
    if not found:
        found[frozenset({(0, 0)})] = None
    return tuple(found)


def _move_items(moves: int, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Every (offset, move) within reach of a move at the origin, and the move offsets."""
    steps = np.array(MOVE_OFFSETS[moves])
    reach = math.ceil(r) + 2  # two moves of length <= sqrt(2) each, plus r
    cells = _box(reach)
    items = np.array([(x, y, m) for x, y in cells for m in range(len(steps))])
    return items, steps


@lru_cache(maxsize=32)
def _move_conflicts(moves: int, r: float, check: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    items, steps = _move_items(moves, r)
    a0 = items[:, :2].astype(float)
    a1 = a0 + steps[items[:, 2]]
    p = a0[:, None] - a0[None]  # relative position at t
    p1 = a1[:, None] - a1[None]  # at t + 1
    at_ends = _too_close(np.linalg.norm(p, axis=-1), r) | _too_close(np.linalg.norm(p1, axis=-1), r)
    if check == "motion":
        conflict = _too_close(segment_distance(p, p1 - p), r)
    else:
        swap = (np.abs(a0[:, None] - a1[None]).sum(-1) == 0) & (
            np.abs(a1[:, None] - a0[None]).sum(-1) == 0
        )
        conflict = at_ends | swap
    return items, conflict | at_ends, conflict & ~at_ends


@lru_cache(maxsize=32)
def move_templates(moves: int, r: float, check: str) -> tuple[MoveTemplate, ...]:
    """Cliques of moves ``(dx, dy, m)`` covering every pure conflict during a step.

    A member ``(dx, dy, m)`` is move ``m`` leaving the cell at ``anchor + (dx, dy)``.
    Each clique is grown from a pure pair, greedily adding the conflicting move
    that covers the most pure pairs not yet covered, then filled up with any
    conflicting move (a tighter row); cliques are kept only while they cover
    a pure pair that no kept clique covers (a greedy set cover).

    Parameters
    ----------
    moves : {4, 8}
        The grid connectivity (which moves exist, :data:`dpcopt.graph.MOVE_OFFSETS`).
    r : float
        The separation distance, in cell units.
    check : {"motion", "steps"}
        The separation rule during a step.

    Returns
    -------
    tuple of frozenset
        Templates: sets of ``(dx, dy, m)``, translated so that the smallest member has
        offset ``(0, 0)``; empty for ``r <= 0``.

    Examples
    --------
    Under ``steps`` with ``r = 1`` a pure conflict is a swap; each template is a swap and
    one more move that conflicts with both:

    >>> swap = move_templates(4, 1.0, "steps")
    >>> len(swap), all(len(c) == 3 for c in swap)
    (2, True)
    """
    if r <= 0:
        return ()
    items, conflict, pure = _move_conflicts(moves, r, check)
    at_origin = np.flatnonzero((items[:, 0] == 0) & (items[:, 1] == 0))
    nearness = np.abs(items[:, :2]).sum(axis=1)

    def pair_class(i: int, j: int) -> tuple[int, int, int, int]:
        dx, dy = items[j, 0] - items[i, 0], items[j, 1] - items[i, 1]
        a = (int(items[i, 2]), int(dx), int(dy), int(items[j, 2]))
        b = (int(items[j, 2]), int(-dx), int(-dy), int(items[i, 2]))
        return min(a, b)

    classes = {pair_class(int(i), int(j)) for i in at_origin for j in np.flatnonzero(pure[i])}

    def covered_by(members: list[int]) -> set:
        return {pair_class(a, b) for a in members for b in members if a != b and pure[a, b]}

    candidates: dict[MoveTemplate, set] = {}
    for i in at_origin:
        for j in np.flatnonzero(pure[i]):
            members = [int(i), int(j)]
            ok = conflict[members].all(axis=0)
            ok[members] = False
            while ok.any():
                pool = np.flatnonzero(ok)
                gain = pure[np.ix_(pool, members)].sum(axis=1)
                best = pool[np.lexsort((nearness[pool], -gain))[0]]
                members.append(int(best))
                ok &= conflict[best]
                ok[best] = False
            key = _normalise([tuple(int(v) for v in items[c]) for c in members])
            candidates.setdefault(key, covered_by(members))
    chosen: list[MoveTemplate] = []
    left = set(classes)
    while left:
        best = max(candidates, key=lambda c: (len(candidates[c] & left), -len(c)))
        if not candidates[best] & left:
            break
        chosen.append(best)
        left -= candidates[best]
    return tuple(chosen)


def _pure_pairs(template: list[tuple[int, int, int]], moves: int, r: float, check: str):
    items, _, pure = _move_conflicts(moves, r, check)
    radius = math.ceil(r) + 2
    side = 2 * radius + 1
    m_count = len(MOVE_OFFSETS[moves])

    def index(dx: int, dy: int, m: int) -> int:
        return ((dx + radius) * side + (dy + radius)) * m_count + m

    pairs = []
    for a in range(len(template)):
        for b in range(a + 1, len(template)):
            (x0, y0, m0), (x1, y1, m1) = template[a], template[b]
            if pure[index(0, 0, m0), index(x1 - x0, y1 - y0, m1)]:
                pairs.append((a, b))
    return pairs


def _anchored(graph: GridGraph, offsets: np.ndarray, pad: int) -> np.ndarray:
    """Node at ``anchor + offset`` for every anchor of the padded map: ``(anchors, members)``."""
    h, w = graph.height, graph.width
    padded = np.full((h + 2 * pad, w + 2 * pad), -1, dtype=np.int64)
    padded[pad : pad + h, pad : pad + w] = graph.index
    ys, xs = np.mgrid[0 : h + 2 * pad, 0 : w + 2 * pad]
    ax, ay = xs.ravel(), ys.ravel()  # anchors in padded coordinates
    x = ax[:, None] + offsets[None, :, 0]
    y = ay[:, None] + offsets[None, :, 1]
    inside = (x >= 0) & (y >= 0) & (x < w + 2 * pad) & (y < h + 2 * pad)
    out = np.full(x.shape, -1, dtype=np.int64)
    out[inside] = padded[y[inside], x[inside]]
    return out


def _unique_rows(rows: list[np.ndarray]) -> list[np.ndarray]:
    seen: dict[tuple[int, ...], None] = {}
    for row in rows:
        if len(row):
            seen.setdefault(tuple(sorted(int(v) for v in row)), None)
    return [np.array(r, dtype=np.int64) for r in seen]


def cell_clique_rows(graph: GridGraph, r: float) -> list[np.ndarray]:
    """Node sets of ``graph`` that pairwise conflict, covering every conflicting pair.

    Singletons (one cell: two agents may not share it) are kept only for cells
    that no larger set contains.

    Parameters
    ----------
    graph : GridGraph
        The grid graph; its nodes index the result.
    r : float
        The separation distance, in cell units.

    Returns
    -------
    list of numpy.ndarray
        Distinct sorted int arrays of node indices; empty for ``r <= 0``.

    Examples
    --------
    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.empty(3, 2), moves=4)
    >>> sorted(r.tolist() for r in cell_clique_rows(g, 1.2))[:3]
    [[0, 1], [0, 3], [1, 2]]
    """
    rows: list[np.ndarray] = []
    pad = 2 * math.ceil(r) + 1  # a normalised template spans at most 2 ceil(r) each way
    for template in cell_templates(r):
        offsets = np.array(sorted(template), dtype=np.int64).reshape(-1, 2)
        nodes = _anchored(graph, offsets, pad)
        rows.extend(row[row >= 0] for row in nodes)
    rows = _unique_rows(rows)
    covered = np.zeros(graph.num_nodes, dtype=bool)
    for row in rows:
        if len(row) > 1:
            covered[row] = True
    return [row for row in rows if len(row) > 1 or not covered[row[0]]]


def move_clique_rows(graph: GridGraph, r: float, check: str) -> list[np.ndarray]:
    """Sets of legal moves (as ``node * M + move``) that pairwise conflict during a step.

    Together with :func:`cell_clique_rows` at both ends of a step they exclude
    every pair of moves that the rule ``check`` forbids. Only sets holding a pure
    conflict (one during the step alone) are returned.

    Parameters
    ----------
    graph : GridGraph
        The grid graph; ``M`` is ``graph.num_moves`` (the wait is move 0).
    r : float
        The separation distance, in cell units.
    check : {"motion", "steps"}
        The separation rule during a step.

    Returns
    -------
    list of numpy.ndarray
        Distinct sorted int arrays of ``node * M + move``; empty for ``r <= 0``.

    Examples
    --------
    Two cells side by side: the swap (0 moving right, move 1; 1 moving left, move 3)
    and the wait at node 0 are one clique.

    >>> from dpcopt.graph import grid_graph
    >>> from dpcopt.scenario import GridMap
    >>> g = grid_graph(GridMap.empty(2, 1), moves=4)
    >>> [r.tolist() for r in move_clique_rows(g, 1.0, "steps")]
    [[0, 1, 8]]
    >>> move_clique_rows(g, 0.0, "motion")
    []
    """
    rows: list[np.ndarray] = []
    m_count = graph.num_moves
    pad = 2 * (math.ceil(r) + 2) + 1
    for template in move_templates(graph.moves, r, check):
        members = sorted(template)
        pairs = _pure_pairs(members, graph.moves, r, check)
        spec = np.array(members, dtype=np.int64)
        nodes = _anchored(graph, spec[:, :2], pad)
        legal = nodes >= 0
        legal[legal] = (
            graph.neighbors[nodes[legal], np.broadcast_to(spec[:, 2], nodes.shape)[legal]] >= 0
        )
        # Keep an anchor only where a pure conflict survives: otherwise the cell rows suffice.
        keep = np.zeros(len(nodes), dtype=bool)
        for a, b in pairs:
            keep |= legal[:, a] & legal[:, b]
        coords = nodes * m_count + spec[:, 2]
        rows.extend(coords[i][legal[i]] for i in np.flatnonzero(keep))
    return _unique_rows(rows)
