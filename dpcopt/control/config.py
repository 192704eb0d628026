"""A fully resolved control problem: :class:`ControlConfig`.

Everything the simulator needs, in metres and seconds, validated at
construction. Build one in code, or from a scenario's ``control:`` section
with :func:`dpcopt.control.parse.config_from_scenario` (which names the file
and key of any mistake).

Examples
--------
>>> import numpy as np
>>> from dpcopt.control.references import Desired, PiecewiseLinearReference
>>> from dpcopt.formation.topology import Topology
>>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
>>> cfg = ControlConfig(names=("a", "b"), position=[[0, 0], [3, 0]],
...     desired=Desired(ref, [[0, 0], [2, 0]]), topology=Topology.complete(("a", "b")),
...     duration=1.0)
>>> cfg.num_agents, cfg.dimension, cfg.num_steps, cfg.pinning.tolist()
(2, 2, 100, [1.0, 0.0])
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from dpcopt.control.links import LinkSpec, RangeTopology
from dpcopt.control.potential import Obstacles
from dpcopt.control.references import Desired
from dpcopt.errors import InputError
from dpcopt.formation.topology import SwitchingTopology, Topology

__all__ = ["ControlConfig", "DEFAULTS"]

DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        "gamma": 2.0,
        "l0": 1.0,
        "pinning": 1.0,
        "R": 3.0,
        "r": 1.0,
        "step": 0.01,
        "duration": 350.0,
        "record_step": 0.1,
        "approach_tolerance": 0.5,
        "tracking_times": (0.0, 10.0, 20.0, 30.0, 40.0, 50.0),
    }
)


def _array(value: Any, shape: tuple[int, int], key: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"expected a {shape[0]}x{shape[1]} array of numbers", key=key) from None
    if a.shape != shape:
        raise InputError(f"expected shape {shape}", key=key, value=list(a.shape))
    if not np.all(np.isfinite(a)):
        raise InputError("expected finite numbers", key=key, value="nan or inf")
    a.setflags(write=False)
    return a


def _positive(value: Any, key: str, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError("expected a number", key=key, value=value)
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InputError(
            "expected a finite number " + (">= 0" if allow_zero else "> 0"), key=key, value=value
        )
    return v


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
        Detection radius and safe distance between agents, ``0 < r < R``.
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
    R: float = DEFAULTS["R"]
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
            raise InputError("expected unique agent names", key="agents", value=list(names))
        set_(self, "names", names)
        pos = np.asarray(self.position, dtype=float)
        if pos.ndim != 2 or pos.shape[1] not in (2, 3):
            raise InputError(
                "expected (K, 2) or (K, 3) positions",
                key="control.initial.position",
                value=list(pos.shape),
            )
        d = pos.shape[1]
        set_(self, "position", _array(pos, (k, d), "control.initial.position"))
        vel = np.zeros((k, d)) if self.velocity is None else self.velocity
        set_(self, "velocity", _array(vel, (k, d), "control.initial.velocity"))
        est = self.position if self.estimate is None else self.estimate
        set_(self, "estimate", _array(est, (k, d), "control.initial.estimate_error"))
        if not isinstance(self.desired, Desired) or self.desired.offsets.shape != (k, d):
            raise InputError(
                f"expected desired positions for {k} agents in {d}-D", key="control.offsets"
            )
        self._check_topology(names)
        if not (0 <= self.leader < k):
            raise InputError("expected an agent index", key="control.leader", value=self.leader)
        for key in ("gamma", "l0", "R", "r", "step", "duration", "approach_tolerance"):
            set_(self, key, _positive(getattr(self, key), f"control.{key}"))
        set_(
            self,
            "obstacle_R",
            self.R if self.obstacle_R is None else _positive(self.obstacle_R, "control.obstacle_R"),
        )
        set_(
            self,
            "obstacle_r",
            self.r if self.obstacle_r is None else _positive(self.obstacle_r, "control.obstacle_r"),
        )
        if not self.r < self.R:
            raise InputError(f"expected r < R = {self.R:g}", key="control.r", value=self.r)
        if not self.obstacle_r < self.obstacle_R:
            raise InputError(
                f"expected obstacle_r < obstacle_R = {self.obstacle_R:g}",
                key="control.obstacle_r",
                value=self.obstacle_r,
            )
        if self.saturation is not None:
            set_(self, "saturation", _positive(self.saturation, "control.saturation"))
        pin = self.pinning
        if pin is None:
            pin = np.zeros(k)
            pin[self.leader] = DEFAULTS["pinning"]
        pin = np.array(pin, dtype=float).reshape(-1)
        if pin.shape != (k,) or np.any(pin < 0) or not np.all(np.isfinite(pin)):
            raise InputError(f"expected {k} gains >= 0", key="control.pinning", value=pin.tolist())
        pin.setflags(write=False)
        set_(self, "pinning", pin)
        ff = pin > 0 if self.feedforward is None else np.array(self.feedforward, dtype=bool)
        if ff.shape != (k,):
            raise InputError(f"expected {k} flags", key="control.feedforward", value=ff.tolist())
        ff.setflags(write=False)
        set_(self, "feedforward", ff)
        obs = Obstacles.build(d) if self.obstacles is None else self.obstacles
        if obs.dimension != d:
            raise InputError(
                f"expected {d}-D obstacles", key="control.obstacles", value=obs.dimension
            )
        set_(self, "obstacles", obs)
        self._check_time()
        set_(self, "parameters", MappingProxyType(dict(self.parameters)))
        if self.avoidance:
            self._check_start()

    def _check_topology(self, names: tuple[str, ...]) -> None:
        spec = self.topology
        if isinstance(spec, (Topology, SwitchingTopology)):
            if tuple(spec.agents) != names:
                raise InputError(
                    "topology agents differ from the scenario's (same order needed)",
                    key="control.topology",
                    value=list(spec.agents),
                )
        elif isinstance(spec, RangeTopology):
            if any(not (0 <= i < len(names)) for i in spec.deaf):
                raise InputError("unknown agent index", key="control.topology", value=spec.deaf)
        else:
            raise InputError(
                "expected a Topology, SwitchingTopology or RangeTopology",
                key="control.topology",
                value=type(spec).__name__,
            )

    def _check_start(self) -> None:
        """Everyone starts outside every barrier: the potential is undefined inside one."""
        for what, pts in (("position", self.position), ("estimate_error", self.estimate)):
            key = f"control.initial.{what}"
            est = "estimated " if what != "position" else ""
            if self.num_agents > 1:
                diff = pts[:, None, :] - pts[None, :, :]
                dist = np.sqrt(np.einsum("kld,kld->kl", diff, diff))
                dist[np.diag_indices(len(pts))] = np.inf
                k, l = np.unravel_index(int(np.argmin(dist)), dist.shape)
                if dist[k, l] <= self.r:
                    raise InputError(
                        f"agents {self.names[k]} and {self.names[l]} start {est}"
                        f"{dist[k, l]:.3g} m apart, expected more than r = {self.r:g}",
                        file=self.source,
                        key=key,
                        value=[self.names[k], self.names[l]],
                    )
            if len(self.obstacles):
                clear = self.obstacles.clearance(pts)
                k, m = np.unravel_index(int(np.argmin(clear)), clear.shape)
                if clear[k, m] <= self.obstacle_r:
                    raise InputError(
                        f"agent {self.names[k]} starts {est}{clear[k, m]:.3g} m from obstacle {m},"
                        f" expected more than obstacle_r = {self.obstacle_r:g}",
                        file=self.source,
                        key=key,
                        value=self.names[k],
                    )

    def _check_time(self) -> None:
        n = round(self.duration / self.step)
        if n < 1 or abs(n * self.step - self.duration) > 1e-9 * max(1.0, self.duration):
            raise InputError(
                f"expected a multiple of step = {self.step:g}",
                key="control.duration",
                value=self.duration,
            )
        every = self.record_every
        if every is None:
            every = max(1, round(DEFAULTS["record_step"] / self.step))
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise InputError("expected an integer >= 1", key="control.record_every", value=every)
        object.__setattr__(self, "record_every", int(every))
        given = self.tracking_times
        if given is None:
            given = [t for t in DEFAULTS["tracking_times"] if t <= self.duration]
        times = tuple(float(_positive(t, "control.tracking_times", allow_zero=True)) for t in given)
        for t in times:
            if t > self.duration + 1e-9:
                raise InputError(
                    f"after the end of the run ({self.duration:g} s)",
                    key="control.tracking_times",
                    value=t,
                )
        object.__setattr__(self, "tracking_times", times)
        if self.settle_time is not None:
            st = _positive(self.settle_time, "control.settle_time", allow_zero=True)
            if st > self.duration:
                raise InputError(
                    f"after the end of the run ({self.duration:g} s)",
                    key="control.settle_time",
                    value=st,
                )
            object.__setattr__(self, "settle_time", st)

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
        """Every parameter of the run, JSON-ready (for reports)."""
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
            "gamma": self.gamma,
            "l0": self.l0,
            "pinning": self.pinning.tolist(),
            "feedforward": self.feedforward.tolist(),
            "R": self.R,
            "r": self.r,
            "obstacle_R": self.obstacle_R,
            "obstacle_r": self.obstacle_r,
            "avoidance": self.avoidance,
            "saturation": self.saturation,
            "step": self.step,
            "duration": self.duration,
            "record_every": self.record_every,
            "tracking_times": list(self.tracking_times),
            "settle_time": self.settle_time,
            "approach_tolerance": self.approach_tolerance,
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
