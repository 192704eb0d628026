"""The team's violations, sparse: only the pairs and steps that violate a constraint.

:func:`~dpcopt.dpc.penalties.pair_violations` returns ``V`` as a dense
``(K, K, T + 1)`` array, which at hundreds of agents is most of DPC's memory
and time although almost every entry is 0. :func:`team_violations` finds the
same nonzero entries without it:

- separation: agents are hashed per step into square buckets as wide as the
  farthest distance at which a hinge can be nonzero (``r``; under ``motion``
  ``r + 2 * longest move``; a swap needs neighbouring cells), so only agents
  in neighbouring buckets at the same step are compared (a spatial hash, as
  MAPF solvers keep their conflict tables);
- communication: the constrained pairs only (:class:`~dpcopt.dpc.penalties.PenaltyModel`).

Each entry is computed by the same floating-point operations, in the same
order, as the dense array's, so the values are identical (tested against it
on random plans in ``tests/test_dpc_sparse.py``).

Examples
--------
>>> from dpcopt.dpc.penalties import pair_violations, penalty_model
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),
...     Agent("b", (1, 0), (1, 0)), Agent("c", (2, 0), (2, 0))), separation=1.0, moves=4,
...     separation_check="steps")
>>> m = penalty_model(s, 2)
>>> cells = np.array([[[0, 0], [1, 0], [2, 0]], [[1, 0]] * 3, [[2, 0]] * 3])
>>> v = team_violations(m, cells)
>>> v.k.tolist(), v.l.tolist(), v.t.tolist(), v.value.tolist(), v.total
([0, 0], [1, 2], [1, 2], [1.0, 1.0], 2.0)
>>> bool(np.array_equal(v.dense(), pair_violations(m, cells)))
True
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.dpc.penalties import TOLERANCE, PenaltyModel, segment_min_distance

__all__ = ["PairViolations", "team_violations"]


class PairViolations:
    """The nonzero entries of ``V`` (:func:`~dpcopt.dpc.penalties.pair_violations`), each pair once.

    ``V`` is symmetric; entry ``i`` is ``V[k[i], l[i], t[i]] = V[l[i], k[i], t[i]]``
    with ``k < l``, sorted by ``(k, l, t)``.

    Parameters
    ----------
    num_agents, horizon : int
        ``K`` and ``T``.
    k, l, t : int arrays
        The entries' pairs (``k < l``) and steps, sorted by ``(k, l, t)``, no repeats.
    value : float array
        Their violations, each above :data:`~dpcopt.dpc.penalties.TOLERANCE`.

    Attributes
    ----------
    total : float
        The total violation, each pair counted once (half the sum of the dense ``V``).
    num_pairs : int
        Pairs with some violation.

    Examples
    --------
    >>> v = PairViolations(3, 1, np.array([0, 0]), np.array([2, 2]), np.array([0, 1]),
    ...     np.array([0.5, 1.0]))
    >>> v.total, v.num_pairs, v.agents().tolist(), v.partners(2).tolist(), bool(v)
    (1.5, 1, [0, 2], [0], True)
    >>> v.dense()[2, 0].tolist()
    [0.5, 1.0]
    """

    def __init__(
        self,
        num_agents: int,
        horizon: int,
        k: np.ndarray,
        l: np.ndarray,
        t: np.ndarray,
        value: np.ndarray,
    ) -> None:
        self.num_agents, self.horizon = int(num_agents), int(horizon)
        self.k = np.asarray(k, dtype=np.int64)
        self.l = np.asarray(l, dtype=np.int64)
        self.t = np.asarray(t, dtype=np.int64)
        self.value = np.asarray(value, dtype=float)
        self.total = float(self.value.sum())
        # Where each pair's run of entries starts (entries are sorted by pair).
        pair = self.k * self.num_agents + self.l
        self._starts = np.flatnonzero(np.r_[True, pair[1:] != pair[:-1]]) if len(pair) else pair
        self.num_pairs = len(self._starts)

    @classmethod
    def from_dense(cls, violation: np.ndarray) -> PairViolations:
        """The sparse form of a dense, symmetric ``V`` (its entries ``k < l``).

        Parameters
        ----------
        violation : (K, K, T + 1) float array

        Returns
        -------
        PairViolations

        Examples
        --------
        >>> v = np.zeros((2, 2, 2)); v[0, 1, 1] = v[1, 0, 1] = 0.5
        >>> PairViolations.from_dense(v).value.tolist()
        [0.5]
        """
        violation = np.asarray(violation, dtype=float)
        k, l, t = np.nonzero(violation > TOLERANCE)  # sorted by (k, l, t)
        once = k < l
        k, l, t = k[once], l[once], t[once]
        return cls(violation.shape[0], violation.shape[2] - 1, k, l, t, violation[k, l, t])

    def __bool__(self) -> bool:
        return len(self.value) > 0

    def any(self, axis: int | tuple[int, ...] | None = None):
        """``V.any(axis)`` of the dense ``V``, for ``axis`` None, 2 or ``(1, 2)``.

        Parameters
        ----------
        axis : None, 2 or (1, 2)
            None: is anything violated; 2: the ``(K, K)`` bool table of violated
            pairs (``K ** 2`` booleans, no steps); ``(1, 2)``: :meth:`conflicted`.

        Returns
        -------
        bool or bool array

        Raises
        ------
        ValueError
            For another ``axis``.
        """
        if axis is None:
            return bool(self)
        if axis == 2:
            out = np.zeros((self.num_agents, self.num_agents), dtype=bool)
            out[self.k, self.l] = out[self.l, self.k] = True
            return out
        if tuple(np.atleast_1d(axis).tolist()) == (1, 2):
            return self.conflicted()
        raise ValueError(f"axis must be None, 2 or (1, 2), got {axis!r}")

    def __getitem__(self, k: int) -> np.ndarray:
        """``V[k]``: agent ``k``'s violations against every agent, a new ``(K, T + 1)`` array.

        Parameters
        ----------
        k : int
            The agent.

        Returns
        -------
        (K, T + 1) float array
        """
        out = np.zeros((self.num_agents, self.horizon + 1))
        mine, theirs = self.k == k, self.l == k
        out[self.l[mine], self.t[mine]] = self.value[mine]
        out[self.k[theirs], self.t[theirs]] = self.value[theirs]
        return out

    def agents(self) -> np.ndarray:
        """The agents with some violation, increasing (``int`` array)."""
        return np.union1d(self.k, self.l)

    def conflicted(self) -> np.ndarray:
        """``(K,)`` bool: the agents with some violation."""
        out = np.zeros(self.num_agents, dtype=bool)
        out[self.k] = True
        out[self.l] = True
        return out

    def partners(self, k: int) -> np.ndarray:
        """The agents ``k`` violates a constraint against, increasing.

        Parameters
        ----------
        k : int
            The agent.

        Returns
        -------
        int array
        """
        return np.union1d(self.l[self.k == k], self.k[self.l == k])

    def pairs(self):
        """Each violated pair's run of entries: ``(k, l, t, value)``, ``t`` increasing.

        Yields
        ------
        k, l : int
            The pair, ``k < l``.
        t : int array
            Its violated steps.
        value : float array
            ``V[k, l, t]`` there.
        """
        ends = np.r_[self._starts[1:], len(self.value)]
        for a, b in zip(self._starts.tolist(), ends.tolist()):
            yield int(self.k[a]), int(self.l[a]), self.t[a:b], self.value[a:b]

    def dense(self) -> np.ndarray:
        """The dense ``(K, K, T + 1)`` ``V`` (small teams and tests only)."""
        out = np.zeros((self.num_agents, self.num_agents, self.horizon + 1))
        out[self.k, self.l, self.t] = self.value
        out[self.l, self.k, self.t] = self.value
        return out


def _candidates(cells: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every ``(k, l, t)``, ``k < l``, whose agents are less than ``reach`` apart at ``t`` (and more)."""
    steps = cells.shape[1]
    b = max(1, int(math.ceil(reach)))
    # Bucket coordinates shifted by one, so that a neighbouring bucket's code stays in the row.
    bx = cells[..., 0] // b + 1
    by = cells[..., 1] // b + 1
    nbx, nby = int(bx.max()) + 2, int(by.max()) + 2
    code = (np.arange(steps)[None, :] * nbx + bx) * nby + by  # (K, T + 1)
    flat = code.ravel()
    order = np.argsort(flat, kind="stable")
    ordered = flat[order]
    src, dst = [], []
    for ox in (-1, 0, 1):
        for oy in (-1, 0, 1):
            target = flat + (ox * nby + oy)
            lo = np.searchsorted(ordered, target, side="left")
            hi = np.searchsorted(ordered, target, side="right")
            count = hi - lo
            total = int(count.sum())
            if total == 0:
                continue
            who = np.repeat(np.arange(len(flat)), count)
            # position inside each range: a running index less the range's first slot
            first = np.repeat(np.cumsum(count) - count, count)
            src.append(who)
            dst.append(order[np.repeat(lo, count) + np.arange(total) - first])
    if not src:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    a, c = np.concatenate(src), np.concatenate(dst)
    ka, kc = a // steps, c // steps
    keep = ka < kc  # each pair once (and never an agent with itself)
    return ka[keep], kc[keep], (a % steps)[keep]


def _pairs_in_groups(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every pair of positions ``(i, j)``, ``i < j`` by position, whose ``codes`` are equal."""
    order = np.argsort(codes, kind="stable")
    ordered = codes[order]
    starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    sizes = np.diff(np.r_[starts, len(ordered)])
    i_all, j_all = [], []
    # groups of two (the usual conflict) at once, larger ones by their size
    for size in np.unique(sizes[sizes > 1]).tolist():
        first = starts[sizes == size]
        a, b = np.triu_indices(size, 1)
        i_all.append(order[first[:, None] + a[None, :]].ravel())
        j_all.append(order[first[:, None] + b[None, :]].ravel())
    if not i_all:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    return np.concatenate(i_all), np.concatenate(j_all)


def _mapf_conflicts(cells: np.ndarray, r: float):
    """The separation entries of ``V`` under ``steps`` with ``r <= 1``: shared cells and swaps.

    Below 1 the node hinge is nonzero only on a shared cell (``r - 0``), and a
    swap adds ``r``; a pair cannot do both at one step (a swap starts on two
    cells), so each entry is ``r``, as the dense array has it.
    """
    steps = cells.shape[1]
    span = int(cells[..., 1].max()) + 1
    cell = cells[..., 0] * span + cells[..., 1]  # (K, T + 1)
    size = int(cell.max()) + 1
    t_all = np.broadcast_to(np.arange(steps), cell.shape)
    i, j = _pairs_in_groups((t_all * size + cell).ravel())
    a, b = np.divmod(i, steps)[0], np.divmod(j, steps)[0]
    vk, vl, vt = np.minimum(a, b), np.maximum(a, b), i % steps
    moved = cell[:, :-1] != cell[:, 1:]
    k, t = np.nonzero(moved)
    src, dst = cell[k, t], cell[k, t + 1]
    forward = (t * size + src) * size + dst
    backward = (t * size + dst) * size + src
    order = np.argsort(forward, kind="stable")
    ordered = forward[order]
    lo = np.searchsorted(ordered, backward, side="left")
    hi = np.searchsorted(ordered, backward, side="right")
    # at most one agent enters a cell's edge from the other end (else a shared cell, found above)
    count = hi - lo
    who = np.repeat(np.arange(len(k)), count)
    first = np.repeat(np.cumsum(count) - count, count)
    other = order[np.repeat(lo, count) + np.arange(int(count.sum())) - first]
    sk, sl, st = k[who], k[other], t[who]
    once = sk < sl
    k_out = np.concatenate([vk, sk[once]])
    l_out = np.concatenate([vl, sl[once]])
    t_out = np.concatenate([vt, st[once]])
    return k_out, l_out, t_out, np.full(len(k_out), float(r))


def team_violations(model: PenaltyModel, cells: np.ndarray) -> PairViolations:
    """The nonzero entries of :func:`~dpcopt.dpc.penalties.pair_violations`, without the dense array.

    Parameters
    ----------
    model : PenaltyModel
    cells : (K, T + 1, 2) int array
        Every agent's path.

    Returns
    -------
    PairViolations
        Equal to ``pair_violations(model, cells)`` entry for entry; memory and
        time grow with the agents' close encounters, not with ``K ** 2``.

    Examples
    --------
    A swap of two neighbours (``steps``): the edge ``0 -> 1`` is violated.

    >>> from dpcopt.dpc.penalties import penalty_model
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),
    ...     Agent("b", (1, 0), (0, 0))), separation=1.0, moves=4, separation_check="steps")
    >>> v = team_violations(penalty_model(s, 1), np.array([[[0, 0], [1, 0]], [[1, 0], [0, 0]]]))
    >>> v.t.tolist(), v.value.tolist()
    ([0], [1.0])
    """
    cells = np.asarray(cells, dtype=np.int64)
    k_all, steps = cells.shape[0], cells.shape[1]
    tau = steps - 1
    parts_k, parts_l, parts_t, parts_v = [], [], [], []
    r = model.separation
    if 0 < r <= 1 and model.check == "steps" and k_all > 1 and steps > 0:
        for part, x in zip((parts_k, parts_l, parts_t, parts_v), _mapf_conflicts(cells, r)):
            part.append(x)
    elif r > 0 and k_all > 1 and steps > 0:
        motion = model.check == "motion"
        reach = r + 2.0 * float(model.graph.step_length.max()) if motion else 0.0
        # the farthest a hinge reaches: r, the motion's reach, or neighbours (a swap)
        k, l, t = _candidates(cells, max(r, reach, 1.5))
        dx = cells[k, t, 0] - cells[l, t, 0]
        dy = cells[k, t, 1] - cells[l, t, 1]
        d2 = dx * dx + dy * dy
        # the dense array's operations, in its order: node hinge, then the edge's
        v = np.zeros(len(k))
        near = d2 < r * r
        v[near] += r - np.sqrt(d2[near])
        inner = t < tau
        if motion:
            sel = np.flatnonzero(inner & (d2 < reach * reach))
            ks, ls, ts = k[sel], l[sel], t[sel]
            d0 = np.stack([dx[sel], dy[sel]], axis=-1).astype(float)
            d1 = (cells[ks, ts + 1] - cells[ls, ts + 1]).astype(float)
            v[sel] += np.maximum(0.0, r - segment_min_distance(d0, d1))
        else:
            sel = np.flatnonzero(inner & (d2 > 0) & (d2 <= 2))
            ks, ls, ts = k[sel], l[sel], t[sel]
            swap = (cells[ks, ts + 1] == cells[ls, ts]).all(-1) & (
                cells[ks, ts] == cells[ls, ts + 1]
            ).all(-1)
            v[sel[swap]] += r
        hit = v != 0.0
        parts_k.append(k[hit])
        parts_l.append(l[hit])
        parts_t.append(t[hit])
        parts_v.append(v[hit])
    once = model.comm_agents < model.comm_partners
    if once.any():
        ck, cl, lim = model.comm_agents[once], model.comm_partners[once], model.comm_limits[once]
        d = cells[ck] - cells[cl]
        dist = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
        with np.errstate(invalid="ignore"):
            hinge = np.where(np.isfinite(lim), np.maximum(0.0, dist - lim), 0.0)
        p, t = np.nonzero(hinge != 0.0)
        parts_k.append(ck[p])
        parts_l.append(cl[p])
        parts_t.append(t)
        parts_v.append(hinge[p, t])
    if not parts_k:
        empty = np.zeros(0, dtype=np.int64)
        return PairViolations(k_all, tau, empty, empty, empty, np.zeros(0))
    k, l, t, v = (np.concatenate(x) for x in (parts_k, parts_l, parts_t, parts_v))
    code = (k * k_all + l) * steps + t
    keys, inverse = np.unique(code, return_inverse=True)
    value = np.zeros(len(keys))
    # separation first, then communication: the dense array's order of additions
    np.add.at(value, inverse, v)
    keep = value > TOLERANCE
    keys, value = keys[keep], value[keep]
    pair, t = np.divmod(keys, steps)
    k, l = np.divmod(pair, k_all)
    return PairViolations(k_all, tau, k, l, t, value)
