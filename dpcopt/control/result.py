"""What a simulation returns: :class:`SimulationResult`.

Trajectories are kept at the recorded steps (every ``record_every``-th step,
the requested tracking times and the last step); the separation and
obstacle monitors run at every integration step.

Conventions: arrays are ``(n, K, d)`` with ``n`` recorded times; the
tracking error is ``desired - position`` (:meth:`SimulationResult.tracking_error`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dpcopt.control.config import ControlConfig

__all__ = ["SimulationResult"]


@dataclass(frozen=True)
class SimulationResult:
    """A closed-loop run (read-only arrays).

    Attributes
    ----------
    names : tuple of str
    t : (n,) array
        Recorded times (s).
    position, velocity, estimate : (n, K, d) arrays
        True ``eta``, ``V`` and estimated ``eta_hat``.
    control : (n, K, d) array
        Applied input ``T_k`` (after saturation).
    desired, desired_velocity : (n, K, d) arrays
        ``eta_kd(t)`` and its velocity.
    config : ControlConfig
    min_distance_steps : float
        Smallest true inter-agent distance over every integration step, among
        pairs closer than ``R`` (``inf`` if no pair ever was).
    breaches : int
        Times a pair came closer than ``r`` (events, counted per pair).
    breach_time : float
        Seconds during which at least one pair was closer than ``r``.
    min_obstacle_clearance_steps : float
        Smallest true clearance to an obstacle (< 0: inside), among agents
        within ``obstacle_R`` of one (``inf`` otherwise).
    obstacle_breaches, obstacle_entries : int
        Times an agent came closer than ``obstacle_r`` to / entered an obstacle.
    obstacle_breach_time : float
    steps, evaluations, retries, guard_failures, rebuilds, switches : int
        Integration statistics: RK4 steps, right-hand-side evaluations, step
        halvings by the barrier guard, halvings that still ended inside a
        barrier, neighbour-list rebuilds, topology changes.
    wall_time : float
        Seconds spent integrating.

    Raises
    ------
    ValueError
        A trajectory array whose shape is not ``(len(t), len(names), config.dimension)``.

    Examples
    --------
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     duration=1.0, step=0.1))
    >>> run.num_agents, run.dimension, run.position.shape, run.steps
    (2, 2, (11, 2, 2), 10)
    """

    names: tuple[str, ...]
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    estimate: np.ndarray
    control: np.ndarray
    desired: np.ndarray
    desired_velocity: np.ndarray
    config: ControlConfig = field(repr=False)
    min_distance_steps: float = np.inf
    breaches: int = 0
    breach_time: float = 0.0
    min_obstacle_clearance_steps: float = np.inf
    obstacle_breaches: int = 0
    obstacle_entries: int = 0
    obstacle_breach_time: float = 0.0
    steps: int = 0
    evaluations: int = 0
    retries: int = 0
    guard_failures: int = 0
    rebuilds: int = 0
    switches: int = 0
    wall_time: float = field(default=0.0, compare=False)

    def __post_init__(self) -> None:
        n = len(self.t)
        shape = (n, len(self.names), self.config.dimension)
        for name in ("position", "velocity", "estimate", "control", "desired", "desired_velocity"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        t = np.asarray(self.t, dtype=float)
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def num_agents(self) -> int:
        return len(self.names)

    @property
    def dimension(self) -> int:
        return int(self.position.shape[2])

    def tracking_error(self) -> np.ndarray:
        """``eps_k(t) = eta_kd(t) - eta_k(t)``: desired (reference + offset) minus true position.

        Returns
        -------
        numpy.ndarray
            Shape ``(n, K, d)`` (m), at the recorded times.

        Examples
        --------
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
        ...     duration=1.0, step=0.1))
        >>> run.tracking_error()[0].tolist()
        [[-2.0, 0.0], [0.0, -1.0]]
        """
        return self.desired - self.position

    def estimation_error(self) -> np.ndarray:
        """``eta_tilde_k(t) = eta_hat_k(t) - eta_k(t)``, the estimation error.

        Returns
        -------
        numpy.ndarray
            Shape ``(n, K, d)`` (m), at the recorded times.

        Examples
        --------
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
        ...     duration=1.0, step=0.1))
        >>> float(abs(run.estimation_error()).max()) < 1e-12  # estimates start exact
        True
        """
        return self.estimate - self.position

    def index_at(self, time: float) -> int:
        """Index of the recorded time closest to ``time``.

        Parameters
        ----------
        time : float
            A time (s); outside the run it gives the first or last index.

        Returns
        -------
        int
            ``argmin |t - time|`` (the first on a tie).

        Examples
        --------
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
        ...     duration=1.0, step=0.1))
        >>> run.index_at(0.42), run.index_at(99.0)
        (4, 10)
        """
        return int(np.argmin(np.abs(self.t - time)))

    def plot(self, *, ax: Any = None) -> Any:
        """:func:`dpcopt.plotting.plot_simulation` of this run (paths, space-time, errors).

        Parameters
        ----------
        ax : sequence of matplotlib.axes.Axes, optional
            ``2 + d`` axes (the second one 3-D), a numpy array of them, or None
            (a new figure): the only option :func:`~dpcopt.plotting.plot_simulation`
            takes, so the signatures match and a misspelt keyword names itself.

        Returns
        -------
        dpcopt.plotting.Panels
            The panels of the figure.

        Examples
        --------
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
        ...     duration=1.0, step=0.1))
        >>> run.plot(ax=[])  # run.plot() draws; see plot_simulation for a figure
        Traceback (most recent call last):
        ...
        ValueError: plot_simulation draws 4 panels (trajectories, space_time, error_x, error_y): got 0
        """
        from dpcopt.plotting.simulation import plot_simulation

        return plot_simulation(self, ax=ax)
