"""The closed loop's right-hand side, vectorised over agents (the hot kernel).

``ClosedLoop.rate(t, S)`` returns ``dS/dt`` for the ``(3, K, d)`` state
``(eta, eta_hat, V)`` of :mod:`dpcopt.control.dynamics` and whether every evaluated pair was outside
its barrier (``||x|| > r``); the integrator halves the step when it was not.
Internal to :mod:`dpcopt.control.simulate`; stateful (neighbour lists, the
topology of the current step).
"""

from __future__ import annotations

import numpy as np

from dpcopt.control.config import ControlConfig
from dpcopt.control.links import CommunicationModel
from dpcopt.control.neighbours import NeighbourLists, obstacle_clearance_pairs

__all__ = ["ClosedLoop"]


class ClosedLoop:
    """Eq. (5) driven by eq. (19), with the estimator of eq. (13).

    Call :meth:`begin_step` before the first :meth:`rate` (it sets the
    topology's matrices) and ``lists.rebuild`` (the neighbour lists), as
    :func:`~dpcopt.control.simulate.simulate` does.

    Parameters
    ----------
    config : ControlConfig
        The problem; its gains, radii, obstacles, topology and desired
        trajectories are read once here.

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
    >>> from dpcopt.control.dynamics import pack
    >>> from dpcopt.formation.topology import Topology
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
    >>> loop = ClosedLoop(cfg)
    >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
    >>> loop.begin_step(0.0, S)
    True
    >>> loop.lists.rebuild(S[0], S[1])
    >>> rate, ok = loop.rate(0.0, S)
    >>> rate.shape, ok, loop.evaluations
    ((3, 2, 2), True, 1)
    """

    def __init__(self, config: ControlConfig) -> None:
        c = config
        self.k, self.d = c.num_agents, c.dimension
        self.desired = c.desired
        self.gamma = c.gamma
        self.links = CommunicationModel(c.topology, c.pinning, c.l0)
        self.pin_ff = c.feedforward.astype(float)[:, None]
        self.has_ff = bool(np.any(c.feedforward))
        self.saturation = c.saturation
        self.avoidance = c.avoidance
        self.R2, self.r2 = c.R**2, c.r**2
        self.oR2, self.or2, self.o_r = c.obstacle_R**2, c.obstacle_r**2, c.obstacle_r
        self.scale = 4.0 * (self.R2 - self.r2)
        self.o_scale = 4.0 * (self.oR2 - self.or2)
        has_obstacles = len(c.obstacles) > 0
        radius = max(c.R, c.obstacle_R if has_obstacles else 0.0)
        self.skin = max(0.5 * radius, 0.25)
        self.lists = NeighbourLists(
            self.k,
            pair_radius=c.R,
            obstacle_radius=c.obstacle_R,
            skin=self.skin,
            obstacles=c.obstacles,
            pair_scale=self.scale,
        )
        self.M: np.ndarray | None = None
        self._target_key: float | None = None
        self._target_value = np.zeros((self.k, self.d))
        self.evaluations = 0

    # -- per step ------------------------------------------------------------
    def begin_step(self, t: float, state: np.ndarray) -> bool:
        """Set the topology held during the step starting at ``t``; True if it changed.

        Parameters
        ----------
        t : float
            The step's start time (s).
        state : numpy.ndarray
            The ``(3, K, d)`` state at ``t``; a range topology reads the true
            positions ``state[0]``.

        Returns
        -------
        bool
            True when the matrices changed (always on the first call), so the
            caller re-evaluates the rate at ``t``.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
        >>> from dpcopt.control.dynamics import pack
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
        >>> loop = ClosedLoop(cfg)
        >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
        >>> loop.begin_step(0.0, S), loop.begin_step(0.5, S)
        (True, False)
        """
        m, e = self.links.matrices(t, state[0])
        if m is self.M:
            return False
        k = self.k
        self.M = m
        # estimator: E (eta_hat - eta) = [-E, E] @ (eta; eta_hat), one product on S[:2]
        self.est_matrix = np.hstack([-e, e])
        # formation law: M (eta_hat + gamma V) = [M, gamma M] @ (eta_hat; V), one on S[1:]
        self.law_matrix = np.hstack([m, self.gamma * m])
        self._target_key = None
        assert self.est_matrix.shape == (k, 2 * k)
        return True

    def ensure_lists(self, state: np.ndarray, rate: np.ndarray, h: float) -> None:
        """Keep the neighbour lists complete for a step of length ``h`` from ``state``.

        Parameters
        ----------
        state : numpy.ndarray
            The ``(3, K, d)`` state; positions and estimates (``state[:2]``)
            are what the lists cover.
        rate : numpy.ndarray
            ``dS/dt`` at ``state``, ``(3, K, d)``: its largest speed (of
            ``rate[:2]``) and acceleration (``rate[2]``) bound how far an agent
            can move in the step.
        h : float
            The step length (s).

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
        >>> from dpcopt.control.dynamics import pack
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
        >>> loop = ClosedLoop(cfg)
        >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
        >>> loop.begin_step(0.0, S)
        True
        >>> loop.lists.rebuild(S[0], S[1])
        >>> loop.ensure_lists(S, loop.rate(0.0, S)[0], 0.01)
        >>> loop.lists.rebuilds
        1
        """
        self.lists.ensure(state[:2], float(np.abs(rate[:2]).max()), float(np.abs(rate[2]).max()), h)

    def _target(self, t: float) -> np.ndarray:
        """``M (eta_d + gamma v_d) - f a_d`` at ``t``: everything that depends on time only.

        RK4 evaluates each time twice (two midpoint stages; a step's end and
        the next step's start), so it is cached.
        """
        if self._target_key == t:
            return self._target_value
        pos_d, vel_d, acc_d = self.desired.at(t)
        value = self.M @ (pos_d + self.gamma * vel_d)
        if self.has_ff:
            value -= self.pin_ff * acc_d
        self._target_key, self._target_value = t, value
        return value

    # -- right-hand side -------------------------------------------------------
    def rate(self, t: float, state: np.ndarray) -> tuple[np.ndarray, bool]:
        """``dS/dt`` and whether every evaluated pair was outside its barrier.

        Parameters
        ----------
        t : float
            Time (s).
        state : numpy.ndarray
            The ``(3, K, d)`` state ``(eta, eta_hat, V)``.

        Returns
        -------
        rate : numpy.ndarray
            ``(d eta/dt, d eta_hat/dt, dV/dt)``, ``(3, K, d)``; ``dV/dt`` is
            the thrust after avoidance and saturation.
        ok : bool
            False when some listed pair (estimates) or agent-obstacle pair is
            at or inside its barrier (``r`` or ``obstacle_r``).

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
        >>> from dpcopt.control.dynamics import pack
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
        >>> loop = ClosedLoop(cfg)
        >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
        >>> loop.begin_step(0.0, S)
        True
        >>> loop.lists.rebuild(S[0], S[1])
        >>> rate, ok = loop.rate(0.0, S)
        >>> rate[0].tolist(), rate[2].tolist()  # -(L + B) z = [[-2, 0], [1, 0]], plus the push apart
        ([[0.0, 0.0], [0.0, 0.0]], [[0.0, -4.0], [-1.0, 4.0]])
        """
        self.evaluations += 1
        k, d = self.k, self.d
        out = np.empty_like(state)
        u = out[2]
        # u = M [(eta_hat - eta_d) + gamma (V - v_d)] + f a_d, with M = -(L + B)
        np.matmul(self.law_matrix, state[1:].reshape(2 * k, d), out=u)
        u -= self._target(t)
        ok = True
        if self.avoidance:
            ok = self._avoid(state[1], u)
        if self.saturation is not None:
            norm2 = np.einsum("kd,kd->k", u, u)
            lim2 = self.saturation * self.saturation
            if np.any(norm2 > lim2):
                u *= np.minimum(1.0, self.saturation / np.sqrt(np.maximum(norm2, 1e-300)))[:, None]
        out[0] = state[2]
        np.matmul(self.est_matrix, state[:2].reshape(2 * k, d), out=out[1])
        out[1] += state[2]
        return out, ok

    def _avoid(self, est: np.ndarray, u: np.ndarray) -> bool:
        """Subtract the potential gradients from ``u`` in place; False if inside a barrier."""
        nb = self.lists
        ok = True
        if len(nb.i):
            x = nb.pairs @ est
            s = np.einsum("pd,pd->p", x, x)
            low = s.min()
            ok = bool(low > self.r2)
            if low < self.R2:  # else every listed pair is beyond R: no force (the usual case)
                den = s - self.r2
                s -= self.R2
                np.minimum(s, 0.0, out=s)
                s /= den * den * den
                x *= s[:, None]
                u -= nb.pairs_t @ x  # pairs_t carries the factor 4 (R^2 - r^2)
        if nb.has_round:
            dv = (nb.round_select @ est - nb.round_centre) * nb.round_axes
            dist = np.sqrt(np.einsum("pd,pd->p", dv, dv))
            gap = dist - nb.round_radius
            low = gap.min()
            ok = ok and bool(low > self.o_r)
            if low * low < self.oR2 or low < 0:
                s = gap * gap
                den = s - self.or2
                g = self.o_scale * np.minimum(s - self.oR2, 0.0) / (den * den * den)
                u -= nb.round_select_t @ ((g * gap / dist)[:, None] * dv)
        if nb.has_boxes:
            p = nb.box_select @ est
            x = p - np.clip(p, nb.box_lo, nb.box_hi)
            s = np.einsum("pd,pd->p", x, x)
            low = s.min()
            ok = ok and bool(low > self.or2)
            if low < self.oR2:
                den = s - self.or2
                g = self.o_scale * np.minimum(s - self.oR2, 0.0) / (den * den * den)
                u -= nb.box_select_t @ (g[:, None] * x)
        return ok

    # -- monitors (true positions) ------------------------------------------------
    def pair_distances2(self, eta: np.ndarray) -> np.ndarray:
        """Squared true distances of the candidate pairs (all pairs within R are among them).

        Parameters
        ----------
        eta : numpy.ndarray
            True positions (m), ``(K, d)``.

        Returns
        -------
        numpy.ndarray
            ``||eta_i - eta_j||^2`` (m^2) for the listed pairs ``(lists.i,
            lists.j)``, ``(P,)``.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
        >>> from dpcopt.control.dynamics import pack
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
        >>> loop = ClosedLoop(cfg)
        >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
        >>> loop.lists.rebuild(S[0], S[1])
        >>> loop.pair_distances2(S[0]).tolist()
        [5.0]
        """
        x = self.lists.pairs @ eta
        return np.einsum("pd,pd->p", x, x)

    def obstacle_clearance(self, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(agent, obstacle, clearance)`` of the candidate agent-obstacle pairs.

        Parameters
        ----------
        eta : numpy.ndarray
            True positions (m), ``(K, d)``.

        Returns
        -------
        tuple of numpy.ndarray
            ``(agent, obstacle, clearance)``, each ``(P,)``: agent index,
            obstacle index (round ones first, as in
            :class:`~dpcopt.control.potential.Obstacles`) and signed clearance
            (m, < 0 inside), round pairs first.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
        >>> from dpcopt.control.dynamics import pack
        >>> from dpcopt.formation.topology import Topology
        >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
        >>> cfg = ControlConfig(names=("a", "b"), position=[[1, 0], [0, 2]],
        ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")))
        >>> loop = ClosedLoop(cfg)
        >>> S = pack(cfg.position, cfg.velocity, cfg.estimate)
        >>> loop.lists.rebuild(S[0], S[1])
        >>> [a.tolist() for a in loop.obstacle_clearance(S[0])]  # no obstacles
        [[], [], []]
        """
        nb = self.lists
        agents = np.concatenate([nb.round_agent, nb.box_agent])
        index = np.concatenate([nb.round_index, nb.box_index])
        return agents, index, obstacle_clearance_pairs(nb, eta)
