"""A fully resolved control problem: :class:`ControlConfig`.

Everything the simulator needs, in metres and seconds, validated at
construction. Build one in code, or from a scenario's ``control:`` section
with :func:`dpcopt.control.parse.config_from_scenario` (which names the file
and key of any mistake). Scalar parameters take their defaults and bounds
from the one table :data:`dpcopt.control_schema.CONTROL`; a config built in
code raises ``TypeError`` / ``ValueError`` (:class:`ConfigError`) naming the
attribute.

Examples
--------
>>> import numpy as np
>>> from dpcopt.control.references import Desired, PiecewiseLinearReference
>>> from dpcopt.formation.topology import Topology
>>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
>>> cfg = ControlConfig(names=("a", "b"), position=[[0, 0], [3, 0]],
...     desired=Desired(ref, [[0, 0], [2, 0]]), topology=Topology.complete(("a", "b")),
...     duration=1.0)
>>> cfg.num_agents, cfg.dimension, cfg.num_steps, cfg.pinning.tolist(), cfg.R
(2, 2, 100, [1.0, 0.0], 3.0)
>>> ControlConfig(names=("a",), position=[[0, 0]], desired=Desired(ref, [[0, 0]]),
...     topology=Topology.complete(("a",)), r=2.0, R=1.5)
Traceback (most recent call last):
...
ValueError: r: expected r < R = 1.5 (got 2.0)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from dpcopt.control.links import LinkSpec, RangeTopology
from dpcopt.control.potential import Obstacles
from dpcopt.control.references import Desired
from dpcopt.control_schema import CONFIG_ATTRIBUTES, DEFAULTS, check_config_values
from dpcopt.formation.topology import SwitchingTopology, Topology

__all__ = ["ControlConfig", "ConfigError", "DEFAULTS"]

_MISSING = object()


class ConfigError(ValueError):
    """An invariant of :class:`ControlConfig` broken: names the attribute.

    A :class:`ValueError`, so code that catches those catches this too.

    Parameters
    ----------
    attribute : str
        The attribute of :class:`ControlConfig` at fault; kept as ``attribute``.
    reason : str
        What was expected; kept as ``reason``.
    value : Any, optional
        The offending value, shown in the message; kept as ``value``
        (``has_value`` says whether one was given).

    Examples
    --------
    >>> str(ConfigError("leader", "expected an agent index", 5))
    'leader: expected an agent index (got 5)'
    """

    def __init__(self, attribute: str, reason: str, value: Any = _MISSING) -> None:
        self.attribute, self.reason, self.value = attribute, reason, value
        self.has_value = value is not _MISSING
        got = "" if value is _MISSING else f" (got {value!r})"
        super().__init__(f"{attribute}: {reason}{got}")


def _array(value: Any, shape: tuple[int, int], attribute: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{attribute}: expected a {shape[0]}x{shape[1]} array of numbers") from None
    if a.shape != shape:
        raise ConfigError(attribute, f"expected shape {shape}", list(a.shape))
    if not np.all(np.isfinite(a)):
        raise ConfigError(attribute, "expected finite numbers", "nan or inf")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class ControlConfig:
    """Leader-follower formation control with estimation and avoidance (eqs. 5-19).

    Parameters
    ----------
    names : tuple of str
        The agents, ``K`` of them.
    position, velocity : (K, d) array_like
        Initial true positions (m) and velocities (m/s); velocity defaults to 0.
    estimate : (K, d) array_like or None
        Initial estimates ``eta_hat(0)``; ``None``: equal to ``position``.
    desired : Desired
        ``eta_kd(t)``: a reference plus formation offsets.
    topology : Topology, SwitchingTopology or RangeTopology
        Communication graph of the formation law and the estimator.
    gamma, l0 : float
        Velocity gain of eq. (19) and estimator gain of eq. (13).
    pinning : (K,) array_like or None
        ``b_k``: gain with which agent ``k`` follows its own desired
        trajectory; ``None``: ``DEFAULTS["pinning"]`` for the leader, 0 else.
    feedforward : (K,) array_like of bool or None
        Agents that add their desired acceleration; ``None``: the pinned ones.
    R, r : float
        Detection radius and safe distance between agents, ``0 < r < R``;
        ``R`` None: ``3 r``.
    obstacle_R, obstacle_r : float or None
        The same for obstacles; ``None``: ``R`` and ``r``.
    avoidance : bool
        False drops the potential (the linear closed loop).
    saturation : float or None
        Largest ``||T_k||`` (m/s^2); ``None``: unlimited.
    obstacles : Obstacles or None
    step, duration : float
        RK4 step and simulated time (s); ``duration`` a multiple of ``step``.
    record_every : int or None
        Keep every m-th step; ``None``: every ``DEFAULTS["record_step"]`` s.
    tracking_times : sequence of float or None
        Times (s) at which the tracking error is reported (always recorded);
        ``None``: those of ``DEFAULTS["tracking_times"]`` within the run.
    settle_time : float or None
        Start of the "settled" window of the distance metrics; ``None``: the
        approach time.
    approach_tolerance : float
        Tracking error (m) under which the formation counts as arrived.
    leader : int
    parameters : mapping
        Free-form provenance (cell size, reference description...), reported.
    source : str or None
        The scenario file, for messages.

    Raises
    ------
    TypeError or ValueError
        (:class:`ConfigError` for most invariants) naming the attribute: a
        wrong shape, a value out of bounds, a topology whose agents differ
        from ``names``, or (with ``avoidance``) agents that start within ``r``
        of each other or within ``obstacle_r`` of an obstacle.

    Examples
    --------
    >>> from dpcopt.control.references import Desired, PiecewiseLinearReference
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> cfg = ControlConfig(names=("a", "b"), position=[[0, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 3]]), topology=Topology.complete(("a", "b")),
    ...     gamma=3.0, duration=2.0, step=0.05)
    >>> cfg.num_steps, cfg.record_every, cfg.obstacle_r, cfg.feedforward.tolist()
    (40, 2, 1.0, [True, False])
    >>> ControlConfig(names=("a", "b"), position=[[0, 0], [0, 0.5]],
    ...     desired=Desired(ref, [[0, 0], [0, 3]]), topology=Topology.complete(("a", "b")))
    Traceback (most recent call last):
    ...
    dpcopt.control.config.ConfigError: position: agents a and b start 0.5 m apart, expected more than r = 1 (got ['a', 'b'])
    """

    names: tuple[str, ...]
    position: np.ndarray
    desired: Desired
    topology: LinkSpec
    velocity: np.ndarray | None = None
    estimate: np.ndarray | None = None
    gamma: float = DEFAULTS["gamma"]
    l0: float = DEFAULTS["l0"]
    pinning: np.ndarray | None = None
    feedforward: np.ndarray | None = None
    R: float | None = None
    r: float = DEFAULTS["r"]
    obstacle_R: float | None = None
    obstacle_r: float | None = None
    avoidance: bool = True
    saturation: float | None = None
    obstacles: Obstacles | None = None
    step: float = DEFAULTS["step"]
    duration: float = DEFAULTS["duration"]
    record_every: int | None = None
    tracking_times: Sequence[float] | None = None
    settle_time: float | None = None
    approach_tolerance: float = DEFAULTS["approach_tolerance"]
    leader: int = 0
    parameters: Mapping[str, Any] = field(default_factory=dict, compare=False)
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        names = tuple(self.names)
        k = len(names)
        if k < 1 or len(set(names)) != k:
            raise ConfigError("names", "expected unique agent names", list(names))
        set_(self, "names", names)
        pos = np.asarray(self.position, dtype=float)
        if pos.ndim != 2 or pos.shape[1] not in (2, 3):
            raise ConfigError("position", "expected (K, 2) or (K, 3) positions", list(pos.shape))
        d = pos.shape[1]
        set_(self, "position", _array(pos, (k, d), "position"))
        vel = np.zeros((k, d)) if self.velocity is None else self.velocity
        set_(self, "velocity", _array(vel, (k, d), "velocity"))
        est = self.position if self.estimate is None else self.estimate
        set_(self, "estimate", _array(est, (k, d), "estimate"))
        if not isinstance(self.desired, Desired):
            raise TypeError(f"desired: expected a Desired, got {type(self.desired).__name__}")
        if self.desired.offsets.shape != (k, d):
            raise ConfigError("desired", f"expected offsets for {k} agents in {d}-D")
        self._check_topology(names)
        if isinstance(self.leader, bool) or not isinstance(self.leader, (int, np.integer)):
            raise TypeError(f"leader: expected an agent index, got {self.leader!r}")
        if not (0 <= self.leader < k):
            raise ConfigError("leader", "expected an agent index", self.leader)
        # the scalars: bounds, defaults and relations (r < R, duration a multiple of step...)
        given = {a: getattr(self, a) for a in CONFIG_ATTRIBUTES}
        given["avoidance"] = bool(given["avoidance"])
        if given["tracking_times"] is not None:
            given["tracking_times"] = list(given["tracking_times"])
        for a, v in check_config_values(given).items():
            set_(self, a, tuple(v) if a == "tracking_times" else v)
        pin = self.pinning
        if pin is None:
            pin = np.zeros(k)
            pin[self.leader] = DEFAULTS["pinning"]
        pin = np.array(pin, dtype=float).reshape(-1)
        if pin.shape != (k,) or np.any(pin < 0) or not np.all(np.isfinite(pin)):
            raise ConfigError("pinning", f"expected {k} gains >= 0", pin.tolist())
        pin.setflags(write=False)
        set_(self, "pinning", pin)
        ff = pin > 0 if self.feedforward is None else np.array(self.feedforward, dtype=bool)
        if ff.shape != (k,):
            raise ConfigError("feedforward", f"expected {k} flags", ff.tolist())
        ff.setflags(write=False)
        set_(self, "feedforward", ff)
        obs = Obstacles.build(d) if self.obstacles is None else self.obstacles
        if not isinstance(obs, Obstacles):
            raise TypeError(f"obstacles: expected Obstacles, got {type(obs).__name__}")
        if obs.dimension != d:
            raise ConfigError("obstacles", f"expected {d}-D obstacles", obs.dimension)
        set_(self, "obstacles", obs)
        set_(self, "parameters", MappingProxyType(dict(self.parameters)))
        if self.avoidance:
            self._check_start()

    def _check_topology(self, names: tuple[str, ...]) -> None:
        spec = self.topology
        if isinstance(spec, (Topology, SwitchingTopology)):
            if tuple(spec.agents) != names:
                raise ConfigError(
                    "topology",
                    "agents differ from names (same order needed)",
                    list(spec.agents),
                )
        elif isinstance(spec, RangeTopology):
            if any(not (0 <= i < len(names)) for i in spec.deaf):
                raise ConfigError("topology", "unknown agent index in deaf", spec.deaf)
        else:
            raise TypeError(
                "topology: expected a Topology, SwitchingTopology or RangeTopology,"
                f" got {type(spec).__name__}"
            )

    def _check_start(self) -> None:
        """Everyone starts outside every barrier: the potential is undefined inside one."""
        for what, pts in (("position", self.position), ("estimate", self.estimate)):
            est = "estimated " if what != "position" else ""
            if self.num_agents > 1:
                diff = pts[:, None, :] - pts[None, :, :]
                dist = np.sqrt(np.einsum("kld,kld->kl", diff, diff))
                dist[np.diag_indices(len(pts))] = np.inf
                k, l = np.unravel_index(int(np.argmin(dist)), dist.shape)
                if dist[k, l] <= self.r:
                    raise ConfigError(
                        what,
                        f"agents {self.names[k]} and {self.names[l]} start {est}"
                        f"{dist[k, l]:.3g} m apart, expected more than r = {self.r:g}",
                        [self.names[k], self.names[l]],
                    )
            if len(self.obstacles):
                clear = self.obstacles.clearance(pts)
                k, m = np.unravel_index(int(np.argmin(clear)), clear.shape)
                if clear[k, m] <= self.obstacle_r:
                    raise ConfigError(
                        what,
                        f"agent {self.names[k]} starts {est}{clear[k, m]:.3g} m from obstacle {m},"
                        f" expected more than obstacle_r = {self.obstacle_r:g}",
                        self.names[k],
                    )

    @property
    def num_agents(self) -> int:
        return len(self.names)

    @property
    def dimension(self) -> int:
        return int(self.position.shape[1])

    @property
    def num_steps(self) -> int:
        return int(round(self.duration / self.step))

    def describe(self) -> dict[str, Any]:
        """Every parameter of the run, JSON-ready (for reports).

        Returns
        -------
        dict of str to Any
            Agents, leader (by name), dimension, the scalar attributes of
            :data:`~dpcopt.control_schema.CONFIG_ATTRIBUTES`, pinning,
            feedforward, the initial state (``initial_estimate_error`` as
            ``estimate - position``), offsets, the topology (adjacency, schedule
            or range), the obstacles, and then ``parameters``.

        Examples
        --------
        >>> from dpcopt.control.references import Desired, PiecewiseLinearReference
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a",), position=[[1, 0]], desired=Desired(ref, [[0, 0]]),
        ...     topology=Topology.complete(("a",)))
        >>> d = cfg.describe()
        >>> d["leader"], d["topology"], d["obstacles"]
        ('a', {'adjacency': [[0.0]]}, {'round': [], 'boxes': []})
        """
        spec = self.topology
        if isinstance(spec, RangeTopology):
            topo: Any = {
                "range": spec.range,
                "weight": spec.weight,
                "deaf": [self.names[i] for i in spec.deaf],
            }
        elif isinstance(spec, SwitchingTopology):
            topo = {
                "schedule": [
                    {"from": a, "to": b, "adjacency": t.adjacency.tolist()}
                    for a, b, t in spec.windows
                ]
            }
        else:
            topo = {"adjacency": spec.adjacency.tolist()}
        return {
            "agents": list(self.names),
            "leader": self.names[self.leader],
            "dimension": self.dimension,
            **{a: getattr(self, a) for a in CONFIG_ATTRIBUTES},
            "tracking_times": list(self.tracking_times),
            "pinning": self.pinning.tolist(),
            "feedforward": self.feedforward.tolist(),
            "initial_position": self.position.tolist(),
            "initial_velocity": self.velocity.tolist(),
            "initial_estimate_error": (self.estimate - self.position).tolist(),
            "offsets": self.desired.offsets.tolist(),
            "topology": topo,
            "obstacles": {
                "round": [
                    [*c, r]
                    for c, r in zip(self.obstacles.centres.tolist(), self.obstacles.radii.tolist())
                ],
                "boxes": [
                    [lo, hi]
                    for lo, hi in zip(
                        self.obstacles.box_lo.tolist(), self.obstacles.box_hi.tolist()
                    )
                ],
            },
            **dict(self.parameters),
        }
