"""Reference trajectories and the desired positions ``eta_kd(t)`` built from them.

A reference gives position, velocity and acceleration at time ``t``:
:class:`CircleReference` (the paper's circular path) and
:class:`PiecewiseLinearReference` (waypoints at a constant speed, or a plan
from ``dpcopt solve`` at a fixed time per step, for one agent or for every
agent at once). :class:`Desired` adds the formation offsets:
``eta_kd(t) = reference(t) + offset_k``.

Examples
--------
>>> import numpy as np
>>> c = CircleReference(centre=(0.0, 0.0), radius=2.0, period=4.0)
>>> [v.round(6).tolist() for v in c.at(1.0)]
[[0.0, 2.0], [-3.141593, 0.0], [-0.0, -4.934802]]
>>> w = PiecewiseLinearReference.waypoints([(0, 0), (3, 4)], speed=1.0)
>>> w.at(2.5)[0].tolist(), w.at(99.0)[1].tolist()
([1.5, 2.0], [0.0, 0.0])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["Reference", "CircleReference", "PiecewiseLinearReference", "Desired"]


class Reference(Protocol):
    """Anything with ``at(t) -> (position, velocity, acceleration)``.

    A :class:`typing.Protocol`: not instantiated, only implemented (by
    :class:`CircleReference` and :class:`PiecewiseLinearReference`).

    Parameters
    ----------
    *args, **kwargs
        Unused: a protocol class cannot be instantiated.

    Attributes
    ----------
    dimension : int
        ``d``, the number of coordinates (2 or 3).

    Examples
    --------
    >>> c = CircleReference(centre=(0.0, 0.0), radius=1.0, period=1.0)
    >>> isinstance(c.dimension, int), len(c.at(0.0))
    (True, 3)
    """

    dimension: int

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2) at time ``t`` (s).

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            ``(position, velocity, acceleration)``, each ``(d,)`` (or
            ``(K, d)`` for one path per agent).

        Examples
        --------
        >>> [v.tolist() for v in PiecewiseLinearReference.waypoints([(1, 2)], speed=1.0).at(3.0)]
        [[1.0, 2.0], [0.0, 0.0], [0.0, 0.0]]
        """
        ...


@dataclass(frozen=True)
class CircleReference:
    """A horizontal circle at constant speed, counter-clockwise unless ``clockwise``.

    Parameters
    ----------
    centre : sequence of float
        2 or 3 coordinates (3-D: the circle lies at the centre's depth).
    radius : float
        > 0, metres.
    period : float
        > 0, seconds per lap.
    phase : float, default 0.0
        Angle at ``t = 0``, radians (0: on the +x side of the centre).
    clockwise : bool, default False
        Travel clockwise (seen from +z) instead of counter-clockwise.

    Raises
    ------
    ValueError
        A centre without 2 or 3 finite coordinates, or a radius or period that
        is not a finite number > 0.

    Examples
    --------
    >>> c = CircleReference(centre=(1.0, 0.0, -5.0), radius=2.0, period=10.0, clockwise=True)
    >>> c.dimension, round(c.speed, 6), c.at(0.0)[0].tolist()
    (3, 1.256637, [3.0, 0.0, -5.0])
    """

    centre: tuple[float, ...]
    radius: float
    period: float
    phase: float = 0.0
    clockwise: bool = False

    def __post_init__(self) -> None:
        centre = tuple(float(c) for c in self.centre)
        if len(centre) not in (2, 3) or not all(math.isfinite(c) for c in centre):
            raise ValueError(f"expected 2 or 3 finite coordinates, got {self.centre!r}")
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise ValueError(f"expected radius > 0, got {self.radius!r}")
        if not (self.period > 0 and math.isfinite(self.period)):
            raise ValueError(f"expected period > 0, got {self.period!r}")
        object.__setattr__(self, "centre", centre)

    @property
    def dimension(self) -> int:
        return len(self.centre)

    @property
    def speed(self) -> float:
        return 2.0 * math.pi * self.radius / self.period

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and acceleration (m/s^2) at time ``t``, each ``(d,)``.

        Parameters
        ----------
        t : float
            Time (s); any real (the circle repeats every ``period``).

        Returns
        -------
        tuple of numpy.ndarray
            ``(position, velocity, acceleration)``; in 3-D the depth
            coordinate is the centre's, with zero velocity and acceleration.

        Examples
        --------
        >>> c = CircleReference(centre=(0.0, 0.0), radius=1.0, period=4.0)
        >>> [(v.round(6) + 0.0).tolist() for v in c.at(0.0)]
        [[1.0, 0.0], [0.0, 1.570796], [-2.467401, 0.0]]
        """
        w = (-1.0 if self.clockwise else 1.0) * 2.0 * math.pi / self.period
        a = w * t + self.phase
        c, s, rho = math.cos(a), math.sin(a), self.radius
        pad = (0.0,) * (self.dimension - 2)
        pos = np.array((self.centre[0] + rho * c, self.centre[1] + rho * s) + self.centre[2:])
        vel = np.array((-rho * w * s, rho * w * c) + pad)
        acc = np.array((-rho * w * w * c, -rho * w * w * s) + pad)
        return pos, vel, acc


@dataclass(frozen=True)
class PiecewiseLinearReference:
    """Straight segments between points reached at given times; holds the last point.

    Parameters
    ----------
    times : (n,) array
        Strictly increasing, ``times[0] = 0``.
    points : (n, d) or (K, n, d) array
        One path, or one path per agent (all with the same times), metres;
        ``d`` is 2 or 3.

    The acceleration is 0 (it is a sum of impulses at the corners, which no
    vehicle can follow; the feedback absorbs them).

    Raises
    ------
    ValueError
        Times not strictly increasing from 0, points of the wrong shape, or
        points that are not finite.

    Examples
    --------
    >>> ref = PiecewiseLinearReference([0.0, 2.0], [[0.0, 0.0], [2.0, 0.0]])
    >>> ref.at(1.0)[0].tolist(), ref.end_time
    ([1.0, 0.0], 2.0)
    """

    times: np.ndarray
    points: np.ndarray

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        points = np.array(self.points, dtype=float)
        if times.ndim != 1 or len(times) < 1 or times[0] != 0 or np.any(np.diff(times) <= 0):
            raise ValueError("expected strictly increasing times starting at 0")
        if points.ndim not in (2, 3) or points.shape[-2] != len(times):
            raise ValueError(f"expected points of shape (n, d) or (K, n, d), n={len(times)}")
        if points.shape[-1] not in (2, 3) or not np.all(np.isfinite(points)):
            raise ValueError("expected finite points with 2 or 3 coordinates")
        seg = np.diff(points, axis=-2) / np.diff(times)[:, None]
        velocity = np.concatenate([seg, np.zeros_like(points[..., :1, :])], axis=-2)
        for name, a in (("times", times), ("points", points)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        velocity.setflags(write=False)
        object.__setattr__(self, "_velocity", velocity)
        object.__setattr__(self, "_zero", np.zeros(points.shape[:-2] + points.shape[-1:]))

    @classmethod
    def waypoints(
        cls, points: Sequence[Sequence[float]], *, speed: float
    ) -> PiecewiseLinearReference:
        """Visit ``points`` in order at constant ``speed`` (repeated points are merged).

        Parameters
        ----------
        points : sequence of sequence of float
            The waypoints (m), ``(n, d)``; the first is held at ``t = 0``.
        speed : float
            Speed along the polyline (m/s), finite and > 0.

        Returns
        -------
        PiecewiseLinearReference
            Reaching each point after its distance along the path divided by ``speed``.

        Raises
        ------
        ValueError
            No points, or a speed that is not a finite number > 0.

        Examples
        --------
        >>> PiecewiseLinearReference.waypoints([(0, 0), (0, 0), (3, 4)], speed=2.0).times.tolist()
        [0.0, 2.5]
        """
        p = np.array(points, dtype=float)
        if p.ndim != 2 or len(p) < 1:
            raise ValueError("expected a list of points")
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"expected speed > 0, got {speed!r}")
        keep = np.concatenate([[True], np.any(np.diff(p, axis=0) != 0, axis=1)])
        p = p[keep]
        times = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        return cls(times / speed, p)

    @classmethod
    def uniform(cls, points: np.ndarray, *, step_time: float) -> PiecewiseLinearReference:
        """Point ``i`` at ``i * step_time`` (a plan: ``(K, tau + 1, d)`` or ``(tau + 1, d)``).

        Parameters
        ----------
        points : numpy.ndarray
            Positions (m), ``(n, d)`` or ``(K, n, d)``.
        step_time : float
            Seconds between consecutive points, finite and > 0.

        Returns
        -------
        PiecewiseLinearReference
            With ``times = [0, step_time, 2 step_time, ...]``.

        Raises
        ------
        ValueError
            A step time that is not a finite number > 0 (or bad points).

        Examples
        --------
        >>> PiecewiseLinearReference.uniform([[0, 0], [1, 0]], step_time=0.5).at(0.25)[0].tolist()
        [0.5, 0.0]
        """
        if not (step_time > 0 and math.isfinite(step_time)):
            raise ValueError(f"expected step_time > 0, got {step_time!r}")
        n = np.shape(points)[-2]
        return cls(np.arange(n) * float(step_time), points)

    @property
    def dimension(self) -> int:
        return int(self.points.shape[-1])

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (m), velocity (m/s) and (zero) acceleration at time ``t``.

        Parameters
        ----------
        t : float
            Time (s); before 0 the first segment is extrapolated backwards,
            after :attr:`end_time` the last point is held at zero velocity.

        Returns
        -------
        tuple of numpy.ndarray
            ``(position, velocity, acceleration)``, each ``(d,)`` for one path
            or ``(K, d)`` for one per agent.

        Examples
        --------
        >>> ref = PiecewiseLinearReference([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]])
        >>> [v.tolist() for v in ref.at(0.5)]
        [[0.5, 0.5], [1.0, 1.0], [0.0, 0.0]]
        """
        times = self.times
        i = int(np.searchsorted(times, t, side="right")) - 1
        if i < 0:
            i = 0
        if i >= len(times) - 1:
            return self.points[..., -1, :], self._velocity[..., -1, :], self._zero
        v = self._velocity[..., i, :]
        return self.points[..., i, :] + (t - times[i]) * v, v, self._zero


@dataclass(frozen=True)
class Desired:
    """``eta_kd(t) = reference(t) + offsets[k]`` with velocity and acceleration.

    Parameters
    ----------
    reference : Reference
        One trajectory (formation mode) or one per agent (``points`` of shape
        ``(K, n, d)``: agents tracking their own planned paths).
    offsets : (K, d) array
        Formation offsets (m) (zeros when every agent tracks its own path).

    Raises
    ------
    ValueError
        Offsets that are not ``(K, reference.dimension)``.

    Examples
    --------
    >>> ref = PiecewiseLinearReference.waypoints([(1.0, 1.0)], speed=1.0)
    >>> d = Desired(ref, [[0.0, 0.0], [-2.0, 0.0]])
    >>> d.num_agents, d.at(0.0)[0].tolist()
    (2, [[1.0, 1.0], [-1.0, 1.0]])
    """

    reference: Reference
    offsets: np.ndarray

    def __post_init__(self) -> None:
        off = np.array(self.offsets, dtype=float)
        if off.ndim != 2 or off.shape[1] != self.reference.dimension:
            raise ValueError(
                f"expected (K, {self.reference.dimension}) offsets, got shape {off.shape}"
            )
        off.setflags(write=False)
        object.__setattr__(self, "offsets", off)

    @property
    def num_agents(self) -> int:
        return int(self.offsets.shape[0])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position ``(K, d)``; velocity and acceleration ``(d,)`` or ``(K, d)``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            ``(eta_d, v_d, a_d)``: the desired positions (m, ``(K, d)``) and
            the reference's velocity (m/s) and acceleration (m/s^2), shared by
            every agent (``(d,)``) or per agent (``(K, d)``).

        Examples
        --------
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0), (2.0, 0.0)], speed=1.0)
        >>> [v.tolist() for v in Desired(ref, [[0.0, 1.0]]).at(1.0)]
        [[[1.0, 1.0]], [1.0, 0.0], [0.0, 0.0]]
        """
        p, v, a = self.reference.at(t)
        return self.offsets + p, v, a
