"""DPC's dynamic weights, per pair and per time step, and how they grow (eq. 23).

``W[k, l, t]`` prices pair ``(k, l)``'s violation at step ``t`` (the paper's
"cross points"). It starts at 0 and, after each iteration, grows by a
non-negative increment where the pair violates a constraint, and nowhere else
(eq. 23 asks only ``U >= 0`` there and ``0`` otherwise). ``W`` is symmetric,
``W[k, l] = W[l, k]``, as the paper requires.

Where it grows (``scope``):

- ``step``: at the violated steps only. Agents can then *move* a conflict to
  a cheaper step, which is what unlocks coupled deadlocks (two agents that
  must both change, e.g. one waits while the other ducks into a bay), but it
  also lets a conflict wander in time for many iterations;
- ``pair``: at every step of a pair that violates somewhere (one weight per
  pair, as in Bhattacharya et al. 2010). Conflicts cannot be moved for free,
  so most resolve at once, but when every path of both agents violates the
  other's current path the prices never discriminate and DPC stalls;
- ``both``: the two increments added, which keeps the fast resolution of
  ``pair`` and the time discrimination of ``step``.

How much (``rule``, with ``V`` the violation and ``s`` the size):

- ``constant``: ``W += s``;
- ``proportional``: ``W += s * V`` (for ``pair``, ``V`` is the pair's largest);
- ``multiplicative``: ``W = (1 + s) * W + s`` (geometric growth).

Examples
--------
>>> v = np.zeros((2, 2, 3)); v[0, 1, 1] = v[1, 0, 1] = 0.5
>>> w = increment_weights(np.zeros_like(v), v, rule="constant", step=1.0, scope="step")
>>> w[0, 1].tolist(), w[1, 0].tolist()
([0.0, 1.0, 0.0], [0.0, 1.0, 0.0])
>>> increment_weights(w, v, rule="multiplicative", step=1.0, scope="step")[0, 1].tolist()
[0.0, 3.0, 0.0]
>>> increment_weights(w, v, rule="proportional", step=1.0, scope="step")[0, 1].tolist()
[0.0, 1.5, 0.0]
>>> increment_weights(w, v, rule="constant", step=1.0, scope="pair")[0, 1].tolist()
[1.0, 2.0, 1.0]
>>> increment_weights(w, v, rule="constant", step=1.0, scope="both")[0, 1].tolist()
[1.0, 3.0, 1.0]

At scale the weights are kept sparse (:class:`PairWeights`): a row of ``T + 1``
weights for each pair that ever violated, none for the others, so memory grows
with the conflicts met, not with ``K ** 2``; :func:`increment_weights` is the
dense form (the distributed agents' own row, and the reference in tests).
"""

from __future__ import annotations

import numpy as np

from dpcopt.dpc.conflicts import PairViolations

__all__ = ["INCREMENT_RULES", "SCOPES", "PairWeights", "increment_weights"]

INCREMENT_RULES = ("constant", "proportional", "multiplicative")
SCOPES = ("both", "pair", "step")


def increment_weights(
    weights: np.ndarray, violation: np.ndarray, *, rule: str, step: float, scope: str
) -> np.ndarray:
    """The weights after one increment (a new array).

    Parameters
    ----------
    weights : (K, K, T + 1) array
        Current ``W``, symmetric in its first two axes.
    violation : (K, K, T + 1) array
        ``V[k, l, t] >= 0``, symmetric (:func:`dpcopt.dpc.penalties.pair_violations`).
    rule : {"constant", "proportional", "multiplicative"}
    step : float
        The increment's size ``s > 0``.
    scope : {"both", "pair", "step"}
        Where the weights grow (module docstring).

    Returns
    -------
    (K, K, T + 1) float array
        The new ``W``; ``weights`` is not changed. Entries where nothing is
        violated (for ``pair``: pairs without a violation) keep their value.

    Raises
    ------
    ValueError
        For an unknown ``rule`` or ``scope``.

    Examples
    --------
    >>> v = np.zeros((2, 2, 2)); v[0, 1, 0] = v[1, 0, 0] = 2.0
    >>> increment_weights(np.zeros_like(v), v, rule="proportional", step=0.5, scope="pair")[1, 0]
    array([1., 1.])
    """
    _check(rule, scope)
    out = np.array(weights, dtype=float)
    if scope in ("pair", "both"):
        worst = violation.max(axis=2, keepdims=True)
        _grow(
            out,
            np.broadcast_to(worst > 0, out.shape),
            np.broadcast_to(worst, out.shape),
            rule,
            step,
        )
    if scope in ("step", "both"):
        _grow(out, violation > 0, violation, rule, step)
    return out


def _grow(out: np.ndarray, hit: np.ndarray, violation: np.ndarray, rule: str, step: float) -> None:
    if rule == "constant":
        out[hit] += step
    elif rule == "proportional":
        out[hit] += step * violation[hit]
    else:
        out[hit] = (1.0 + step) * out[hit] + step


def _check(rule: str, scope: str) -> None:
    if rule not in INCREMENT_RULES:
        raise ValueError(f"rule must be one of {', '.join(INCREMENT_RULES)}, got {rule!r}")
    if scope not in SCOPES:
        raise ValueError(f"scope must be one of {', '.join(SCOPES)}, got {scope!r}")


class PairWeights:
    """``W`` kept sparse: one row of ``T + 1`` weights per pair that ever violated.

    A pair without a row has ``W = 0`` at every step. :meth:`grow` is
    :func:`increment_weights` on the dense ``W``, entry for entry (the same
    operations in the same order), so the two agree exactly.

    Parameters
    ----------
    num_agents : int
        ``K``.
    horizon : int
        ``T``: each row covers steps ``0..T``.

    Examples
    --------
    >>> from dpcopt.dpc.conflicts import PairViolations
    >>> w = PairWeights(3, 2)
    >>> v = PairViolations(3, 2, np.array([0]), np.array([2]), np.array([1]), np.array([0.5]))
    >>> w.grow(v, rule="constant", step=1.0, scope="both").row(2).tolist()
    [[1.0, 2.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    >>> w.num_pairs, w.max(), w.neighbours(0).tolist(), w.neighbours(1).tolist()
    (1, 2.0, [2], [])
    """

    def __init__(self, num_agents: int, horizon: int) -> None:
        self.num_agents, self.horizon = int(num_agents), int(horizon)
        self.rows: dict[tuple[int, int], np.ndarray] = {}
        self._near: list[set[int]] = [set() for _ in range(self.num_agents)]

    @classmethod
    def from_dense(cls, weights: np.ndarray) -> PairWeights:
        """The sparse form of a dense, symmetric ``(K, K, T + 1)`` ``W`` (rows of the pairs ``k < l``).

        Parameters
        ----------
        weights : (K, K, T + 1) float array

        Returns
        -------
        PairWeights

        Examples
        --------
        >>> w = np.zeros((2, 2, 3)); w[0, 1, 2] = w[1, 0, 2] = 1.5
        >>> PairWeights.from_dense(w).rows
        {(0, 1): array([0. , 0. , 1.5])}
        """
        weights = np.asarray(weights, dtype=float)
        out = cls(weights.shape[0], weights.shape[2] - 1)
        ks, ls = np.nonzero(np.triu(weights.any(axis=2), 1))
        for k, l in zip(ks.tolist(), ls.tolist()):
            out.rows[(k, l)] = weights[k, l].copy()
            out._near[k].add(l)
            out._near[l].add(k)
        return out

    @property
    def num_pairs(self) -> int:
        """Pairs with a row (every pair that violated since the weights were created)."""
        return len(self.rows)

    def grow(self, violation: PairViolations, *, rule: str, step: float, scope: str) -> PairWeights:
        """One increment where ``violation`` is nonzero (in place; returns ``self``).

        Parameters
        ----------
        violation : PairViolations
            ``V`` of the current plan (:func:`~dpcopt.dpc.conflicts.team_violations`).
        rule : {"constant", "proportional", "multiplicative"}
        step : float
            The increment's size ``s > 0``.
        scope : {"both", "pair", "step"}
            As for :func:`increment_weights`.

        Returns
        -------
        PairWeights
            ``self``, grown.

        Raises
        ------
        ValueError
            For an unknown ``rule`` or ``scope``.
        """
        _check(rule, scope)
        for k, l, t, value in violation.pairs():
            row = self.rows.get((k, l))
            if row is None:
                row = self.rows[(k, l)] = np.zeros(self.horizon + 1)
                self._near[k].add(l)
                self._near[l].add(k)
            if scope in ("pair", "both"):
                worst = float(value.max())
                if rule == "constant":
                    row += step
                elif rule == "proportional":
                    row += step * worst
                else:
                    row[:] = (1.0 + step) * row + step
            if scope in ("step", "both"):
                if rule == "constant":
                    row[t] += step
                elif rule == "proportional":
                    row[t] += step * value
                else:
                    row[t] = (1.0 + step) * row[t] + step
        return self

    def row(self, k: int) -> np.ndarray:
        """``W[k]``: a new dense ``(K, T + 1)`` array (row ``l`` zero without a pair row).

        Parameters
        ----------
        k : int
            The agent.

        Returns
        -------
        (K, T + 1) float array
        """
        out = np.zeros((self.num_agents, self.horizon + 1))
        for l in self._near[k]:
            out[l] = self.rows[(k, l) if k < l else (l, k)]
        return out

    def __getitem__(self, k: int) -> np.ndarray:
        """``W[k]``, as the dense array's row (:meth:`row`).

        Parameters
        ----------
        k : int
            The agent.

        Returns
        -------
        (K, T + 1) float array
        """
        return self.row(k)

    def neighbours(self, k: int) -> np.ndarray:
        """The agents ``k`` has a weight against (they conflicted before), increasing.

        Parameters
        ----------
        k : int
            The agent.

        Returns
        -------
        int array
        """
        return np.array(sorted(self._near[k]), dtype=np.int64)

    def max(self) -> float:
        """The largest weight (0 when there is none)."""
        return max((float(r.max()) for r in self.rows.values()), default=0.0)

    def dense(self) -> np.ndarray:
        """The dense ``(K, K, T + 1)`` ``W`` (small teams and tests only)."""
        out = np.zeros((self.num_agents, self.num_agents, self.horizon + 1))
        for (k, l), row in self.rows.items():
            out[k, l] = out[l, k] = row
        return out
