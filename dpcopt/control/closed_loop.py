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
    """Eq. (5) driven by eq. (19), with the estimator of eq. (13)."""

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
        """Set the topology held during the step starting at ``t``; True if it changed."""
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
        """Keep the neighbour lists complete for a step of length ``h`` from ``state``."""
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
        """``dS/dt`` and whether every evaluated pair was outside its barrier."""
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
        """Squared true distances of the candidate pairs (all pairs within R are among them)."""
        x = self.lists.pairs @ eta
        return np.einsum("pd,pd->p", x, x)

    def obstacle_clearance(self, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(agent, obstacle, clearance)`` of the candidate agent-obstacle pairs."""
        nb = self.lists
        agents = np.concatenate([nb.round_agent, nb.box_agent])
        index = np.concatenate([nb.round_index, nb.box_index])
        return agents, index, obstacle_clearance_pairs(nb, eta)
