"""The plan contract's rules (SCENARIO.md) checked on continuous waypoints.

A trajectory is ``(K, tau + 1, 2)`` positions in the plane, in the grid's
coordinates: cell ``(x, y)`` is the unit square centred on ``(x, y)``, so the
map covers ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``. Between steps every agent
moves in a straight line at constant speed. The rules are those of the grid
validator, read in the plane:

1. ``p_k(0)`` is the start and ``p_k(tau)`` the goal (within 1e-9).
2. Free space: every point of every segment lies in the map and touches no
   blocked square. Blocked squares are closed, so touching one, even at a
   corner, is a violation: this is what forbids corner cutting on the grid,
   where a legal diagonal only passes corners shared by four free cells.
3. Separation ``motion``: the closest approach of two agents along each
   segment (the closed-form minimum of a quadratic in time) is ``>= r``;
   ``steps``: ``>= r`` at the steps, and no swap (each agent at the other's
   previous position, within 1e-9).
4. Communication: ``||p_k(t) - p_l(t)|| <= pi_kl(t)`` at every step, which
   suffices because distance along straight-line motion is convex in time.

There is no move rule: waypoints are not cells. Grid plans are trajectories
too, and a valid grid plan passes every check.

Examples
--------
>>> import numpy as np
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.from_rows(["..", ".@"]), agents=(Agent("a", (0, 1), (1, 0)),))
>>> validate_trajectory(s, [[[0, 1], [1, 0]]]).valid  # a diagonal past the blocked corner
False
>>> validate_trajectory(s, [[[0, 1], [0, 0], [1, 0]]]).valid
True
>>> validate_trajectory(s, [[[0, 1], [0.2, 0.3], [1, 0]]]).valid  # cuts inside free cells
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dpcopt.geometry import closest_approach
from dpcopt.scenario import Scenario

__all__ = [
    "TrajectoryViolation",
    "TrajectoryCheck",
    "validate_trajectory",
    "as_trajectory",
    "segment_touches_box",
    "closest_approach",
    "trajectory_length",
    "trajectory_energy",
    "TOLERANCE",
]

TOLERANCE = 1e-9
"""The contract's tolerance for separation, communication and endpoints."""


@dataclass(frozen=True)
class TrajectoryViolation:
    """One broken rule: which, when (``step``: the segment's first step), who.

    Attributes
    ----------
    rule : str
        ``"horizon"``, ``"start"``, ``"goal"``, ``"free_space"``, ``"separation"``,
        ``"swap"`` or ``"communication"``.
    step : int or None
        The step of the waypoint, or the first step of the segment, where the rule
        breaks; ``None`` for ``horizon``.
    agents : tuple of str
        The agent (one) or pair (two) involved; empty for ``horizon``.
    value : float or None
        The measured quantity: the number of steps found (``horizon``), the miss
        distance (``start``, ``goal``), the distance apart (``separation``,
        ``communication``), in cell units; ``None`` for ``free_space`` and ``swap``.
    message : str
        The violation in words.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=1)
    >>> v = validate_trajectory(s, [[[0, 0], [1.5, 0]]]).violations[0]
    >>> v.rule, v.step, v.agents, v.value
    ('goal', 1, ('a',), 0.5)
    """

    rule: str
    step: int | None
    agents: tuple[str, ...]
    value: float | None
    message: str

    def to_dict(self) -> dict[str, Any]:
        """The violation as JSON data (``agents`` as a list).

        Returns
        -------
        dict
            Keys ``rule``, ``step``, ``agents``, ``value``, ``message``.

        Examples
        --------
        >>> TrajectoryViolation("horizon", None, (), 2.0, "expected 4 waypoints").to_dict()
        {'rule': 'horizon', 'step': None, 'agents': [], 'value': 2.0, 'message': 'expected 4 waypoints'}
        """
        return {
            "rule": self.rule,
            "step": self.step,
            "agents": list(self.agents),
            "value": self.value,
            "message": self.message,
        }


@dataclass(frozen=True)
class TrajectoryCheck:
    """What :func:`validate_trajectory` found; ``length`` and ``energy`` are sums over agents.

    Attributes
    ----------
    violations : tuple of TrajectoryViolation
        Every broken rule, empty for a valid trajectory (``valid`` is then True).
    length : float
        :func:`trajectory_length` of the trajectory, in cell units (measured even
        when it is invalid).
    energy : float
        :func:`trajectory_energy` of the trajectory (squared cell units).

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> check = validate_trajectory(s, [[[0, 0], [1, 0], [2, 0]]])
    >>> check.valid, check.length, check.energy
    (True, 2.0, 2.0)
    """

    violations: tuple[TrajectoryViolation, ...]
    length: float
    energy: float

    @property
    def valid(self) -> bool:
        """True when no rule is broken (``violations`` is empty)."""
        return not self.violations


def as_trajectory(scenario: Scenario, trajectory: Any) -> np.ndarray:
    """``trajectory`` as a float ``(K, T + 1, 2)`` array, in agent order.

    Parameters
    ----------
    scenario : Scenario
        Gives the agents (their number and order).
    trajectory : (K, T + 1, 2) array-like or mapping name -> waypoints
        Positions in cell units, in agent order; a mapping must name every
        agent and no other.

    Returns
    -------
    ndarray of float, shape (K, T + 1, 2)

    Raises
    ------
    ValueError
        Saying what shape was expected and what arrived: agents missing or
        unknown, ragged or non-numeric data, a wrong shape, NaN or infinity.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
    >>> as_trajectory(s, {"a": [[0, 0], [0.5, 0], [1, 0]]}).shape
    (1, 3, 2)
    >>> as_trajectory(s, [[0, 0], [1, 0]])
    Traceback (most recent call last):
    ...
    ValueError: expected a (1, T + 1, 2) array of waypoints, got shape (2, 2)
    """
    if isinstance(trajectory, dict) or hasattr(trajectory, "keys"):
        missing = [n for n in scenario.agent_names if n not in trajectory]
        extra = sorted(set(trajectory) - set(scenario.agent_names))
        if missing or extra:
            raise ValueError(
                f"expected waypoints for agents {list(scenario.agent_names)}, "
                f"missing {missing}, unknown {extra}"
            )
        trajectory = [trajectory[n] for n in scenario.agent_names]
    try:
        arr = np.asarray(trajectory, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            "expected a (K, T + 1, 2) array of waypoints; got ragged or non-numeric data"
        ) from None
    k = scenario.num_agents
    if arr.ndim != 3 or arr.shape[0] != k or arr.shape[1] < 1 or arr.shape[2] != 2:
        raise ValueError(f"expected a ({k}, T + 1, 2) array of waypoints, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("expected finite waypoints, got NaN or infinity")
    return arr


def segment_touches_box(
    p0: np.ndarray, p1: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Whether the segment ``p0 -> p1`` meets each closed box ``[lo, hi]``.

    The slab test (Liang-Barsky): the segment's parameter interval inside each
    axis' slab, intersected; touching a face, edge or corner counts.

    Parameters
    ----------
    p0, p1 : (2,) arrays
        The segment's ends.
    lo, hi : (n, 2) arrays of box corners
        Lower-left and upper-right corners of each box (a ``(2,)`` pair is one box).

    Returns
    -------
    (n,) bool ndarray
        True where the segment meets the closed box.

    Examples
    --------
    >>> import numpy as np
    >>> lo, hi = np.array([[0.5, -0.5]]), np.array([[1.5, 0.5]])  # the square of cell (1, 0)
    >>> segment_touches_box(np.array([0.0, 0.0]), np.array([1.0, 1.0]), lo, hi).tolist()
    [True]
    >>> segment_touches_box(np.array([0.0, 0.1]), np.array([1.0, 1.1]), lo, hi).tolist()
    [False]
    """
    lo = np.atleast_2d(np.asarray(lo, dtype=float))
    hi = np.atleast_2d(np.asarray(hi, dtype=float))
    enter = np.zeros(len(lo))
    leave = np.ones(len(lo))
    for i in range(2):
        e = float(p1[i] - p0[i])
        if e == 0.0:
            inside = (lo[:, i] <= p0[i]) & (p0[i] <= hi[:, i])
            enter = np.where(inside, enter, np.inf)
            continue
        with np.errstate(over="ignore"):  # a tiny e gives +-inf, which is the right answer
            a = (lo[:, i] - p0[i]) / e
            b = (hi[:, i] - p0[i]) / e
        enter = np.maximum(enter, np.minimum(a, b))
        leave = np.minimum(leave, np.maximum(a, b))
    return enter <= leave


def trajectory_length(trajectory: np.ndarray) -> float:
    """Sum over agents of the Euclidean length of the polyline.

    Parameters
    ----------
    trajectory : (K, T + 1, 2) array-like
        Waypoints in cell units, in agent order.

    Returns
    -------
    float
        Total length in cell units.

    Examples
    --------
    >>> trajectory_length([[[0, 0], [3, 4]], [[0, 0], [1, 0]]])
    6.0
    """
    steps = np.diff(np.asarray(trajectory, dtype=float), axis=1)
    return float(np.linalg.norm(steps, axis=-1).sum())


def trajectory_energy(trajectory: np.ndarray) -> float:
    """Sum over agents and steps of ``||p(t + 1) - p(t)||^2``.

    Parameters
    ----------
    trajectory : (K, T + 1, 2) array-like
        Waypoints in cell units, in agent order.

    Returns
    -------
    float
        In squared cell units.

    Examples
    --------
    >>> trajectory_energy([[[0, 0], [3, 4]], [[0, 0], [1, 0]]])
    26.0
    """
    steps = np.diff(np.asarray(trajectory, dtype=float), axis=1)
    return float(np.square(steps).sum())


def validate_trajectory(
    scenario: Scenario, trajectory: Any, *, horizon: int | None = None
) -> TrajectoryCheck:
    """Check continuous waypoints against the scenario's rules (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    trajectory : (K, T + 1, 2) array-like or mapping name -> waypoints
    horizon : int, optional
        The expected ``T`` (default: the scenario's horizon, if it has one).

    Returns
    -------
    TrajectoryCheck

    Raises
    ------
    ValueError
        When ``trajectory`` is not waypoints for the scenario's agents
        (:func:`as_trajectory`); broken rules are violations, not errors.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 3), agents=(Agent("a", (0, 1), (2, 1)),
    ...     Agent("b", (1, 0), (1, 2))), separation=0.5)
    >>> check = validate_trajectory(s, [[[0, 1], [2, 1]], [[1, 0], [1, 2]]])  # they meet at (1, 1)
    >>> [(v.rule, v.step, v.agents) for v in check.violations]
    [('separation', 0, ('a', 'b'))]
    """
    x = as_trajectory(scenario, trajectory)
    tau = x.shape[1] - 1
    expected = scenario.horizon if horizon is None else int(horizon)
    found: list[TrajectoryViolation] = []
    if expected is not None and tau != expected:
        found.append(
            TrajectoryViolation(
                "horizon",
                None,
                (),
                float(tau),
                f"expected {expected + 1} waypoints per agent, got {tau + 1}",
            )
        )
    found += _endpoint_violations(scenario, x)
    found += _free_space_violations(scenario, x)
    found += _separation_violations(scenario, x)
    found += _communication_violations(scenario, x)
    return TrajectoryCheck(tuple(found), trajectory_length(x), trajectory_energy(x))


def _endpoint_violations(scenario: Scenario, x: np.ndarray) -> list[TrajectoryViolation]:
    out = []
    names = scenario.agent_names
    for what, t, cells in (("start", 0, scenario.starts), ("goal", x.shape[1] - 1, scenario.goals)):
        miss = np.linalg.norm(x[:, t] - cells, axis=1)
        for k in np.flatnonzero(miss > TOLERANCE):
            out.append(
                TrajectoryViolation(
                    what,
                    t,
                    (names[k],),
                    float(miss[k]),
                    f"agent {names[k]!r} is at {x[k, t].tolist()} at step {t}, "
                    f"expected its {what} {cells[k].tolist()}",
                )
            )
    return out


def _free_space_violations(scenario: Scenario, x: np.ndarray) -> list[TrajectoryViolation]:
    grid = scenario.grid
    names = scenario.agent_names
    out = []
    low = np.array([-0.5, -0.5])
    high = np.array([grid.width - 0.5, grid.height - 0.5])
    # The map is convex, so waypoints inside it keep whole segments inside it.
    outside = np.any((x < low) | (x > high), axis=-1)
    for k, t in zip(*np.nonzero(outside), strict=True):
        out.append(
            TrajectoryViolation(
                "free_space",
                int(t),
                (names[k],),
                None,
                f"agent {names[k]!r} is off the {grid.width}x{grid.height} map "
                f"at step {t}: {x[k, t].tolist()}",
            )
        )
    blocked = ~grid.free
    if not blocked.any():
        return out
    for k in range(x.shape[0]):
        for t in range(x.shape[1] - 1):
            p0, p1 = x[k, t], x[k, t + 1]
            cell = _first_blocked_touch(blocked, p0, p1)
            if cell is not None:
                out.append(
                    TrajectoryViolation(
                        "free_space",
                        t,
                        (names[k],),
                        None,
                        f"agent {names[k]!r} touches blocked cell {list(cell)} moving from "
                        f"{p0.tolist()} to {p1.tolist()} (steps {t}-{t + 1})",
                    )
                )
    return out


def _first_blocked_touch(
    blocked: np.ndarray, p0: np.ndarray, p1: np.ndarray
) -> tuple[int, int] | None:
    h, w = blocked.shape
    lo = np.minimum(p0, p1)
    hi = np.maximum(p0, p1)
    # Squares [c - 0.5, c + 0.5] that overlap the segment's bounding box.
    x0, y0 = (max(0, math.ceil(v - 0.5)) for v in lo)
    x1, y1 = min(w - 1, math.floor(hi[0] + 0.5)), min(h - 1, math.floor(hi[1] + 0.5))
    if x0 > x1 or y0 > y1:
        return None
    ys, xs = np.nonzero(blocked[y0 : y1 + 1, x0 : x1 + 1])
    if len(xs) == 0:
        return None
    centres = np.stack([xs + x0, ys + y0], axis=1).astype(float)
    hits = segment_touches_box(p0, p1, centres - 0.5, centres + 0.5)
    if not hits.any():
        return None
    c = centres[np.flatnonzero(hits)[0]]
    return int(c[0]), int(c[1])


def _separation_violations(scenario: Scenario, x: np.ndarray) -> list[TrajectoryViolation]:
    r = scenario.separation
    k = x.shape[0]
    if r <= 0 or k < 2:
        return []
    names = scenario.agent_names
    a, b = np.triu_indices(k, 1)
    d = x[a] - x[b]  # (P, T + 1, 2)
    out = []
    if scenario.separation_check == "motion":
        dist = closest_approach(d[:, :-1], d[:, 1:])
        for p, t in zip(*np.nonzero(dist < r - TOLERANCE), strict=True):
            out.append(
                _pair_violation("separation", t, names[a[p]], names[b[p]], dist[p, t], r, "moving")
            )
        return out
    dist = np.linalg.norm(d, axis=-1)
    for p, t in zip(*np.nonzero(dist < r - TOLERANCE), strict=True):
        out.append(_pair_violation("separation", t, names[a[p]], names[b[p]], dist[p, t], r, "at"))
    ab = np.linalg.norm(x[a, 1:] - x[b, :-1], axis=-1)
    ba = np.linalg.norm(x[b, 1:] - x[a, :-1], axis=-1)
    for p, t in zip(*np.nonzero((ab <= TOLERANCE) & (ba <= TOLERANCE)), strict=True):
        out.append(
            TrajectoryViolation(
                "swap",
                int(t),
                (names[a[p]], names[b[p]]),
                None,
                f"agents {names[a[p]]!r} and {names[b[p]]!r} swap places at steps {t}-{t + 1}",
            )
        )
    return out


def _pair_violation(
    rule: str, t: int, ka: str, kb: str, dist: float, r: float, how: str
) -> TrajectoryViolation:
    when = f"moving from step {t} to {t + 1}" if how == "moving" else f"at step {t}"
    return TrajectoryViolation(
        rule,
        int(t),
        (ka, kb),
        float(dist),
        f"agents {ka!r} and {kb!r} come {dist:.6g} apart {when}, expected >= {r:g}",
    )


def _communication_violations(scenario: Scenario, x: np.ndarray) -> list[TrajectoryViolation]:
    tau = x.shape[1] - 1
    if not scenario.has_communication:
        return []
    names = scenario.agent_names
    out = []
    for t, k, l, pi in scenario.communication_pairs(tau):
        dist = float(np.linalg.norm(x[k, t] - x[l, t]))
        if dist > pi + TOLERANCE:
            out.append(
                TrajectoryViolation(
                    "communication",
                    t,
                    (names[k], names[l]),
                    dist,
                    f"agents {names[k]!r} and {names[l]!r} are {dist:.6g} apart at step {t}, "
                    f"expected <= {pi:g}",
                )
            )
    return out
