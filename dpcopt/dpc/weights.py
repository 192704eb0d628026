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
"""

from __future__ import annotations

import numpy as np

__all__ = ["INCREMENT_RULES", "SCOPES", "increment_weights"]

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
    if rule not in INCREMENT_RULES:
        raise ValueError(f"rule must be one of {', '.join(INCREMENT_RULES)}, got {rule!r}")
    if scope not in SCOPES:
        raise ValueError(f"scope must be one of {', '.join(SCOPES)}, got {scope!r}")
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
