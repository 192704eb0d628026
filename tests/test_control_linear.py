"""The closed loop without the potential is linear: compare with its matrix exponential."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from dpcopt.control import (
    CircleReference,
    ControlConfig,
    Desired,
    PiecewiseLinearReference,
    simulate,
)
from dpcopt.control.dynamics import linear_closed_loop
from dpcopt.formation.topology import Topology

NAMES = ("lead", "a", "b", "c")
# a directed graph with a spanning tree rooted at the leader and a cycle a -> b -> c -> a
ADJ = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.7, 0.0, 0.0, 0.4],
        [0.0, 0.9, 0.0, 0.0],
        [0.3, 0.0, 1.1, 0.0],
    ]
)


def _closed_form(cfg: ControlConfig, times: np.ndarray) -> np.ndarray:
    """(n, 3, K, d) states from expm of the affine system, one coordinate at a time."""
    topo = cfg.topology
    lap = topo.laplacian()
    a = linear_closed_loop(lap, cfg.pinning, gamma=cfg.gamma, l0=cfg.l0)
    k = cfg.num_agents
    eta_d = cfg.desired.at(0.0)[0]  # the reference stands still
    m = lap + np.diag(cfg.pinning)
    out = np.empty((len(times), 3, k, cfg.dimension))
    for axis in range(cfg.dimension):
        x0 = np.concatenate(
            [cfg.position[:, axis], cfg.estimate[:, axis], cfg.velocity[:, axis], [1.0]]
        )
        c = np.concatenate([np.zeros(2 * k), m @ eta_d[:, axis]])
        aug = np.zeros((3 * k + 1, 3 * k + 1))
        aug[: 3 * k, : 3 * k] = a
        aug[: 3 * k, -1] = c
        for i, t in enumerate(times):
            x = scipy.linalg.expm(aug * t) @ x0
            out[i, :, :, axis] = x[: 3 * k].reshape(3, k)
    return out


@pytest.mark.parametrize("d", [2, 3])
def test_simulation_matches_matrix_exponential(d: int) -> None:
    rng = np.random.default_rng(10 + d)
    k = len(NAMES)
    ref = PiecewiseLinearReference.waypoints([rng.uniform(-5, 5, d)], speed=1.0)
    cfg = ControlConfig(
        names=NAMES,
        position=rng.uniform(-10, 10, (k, d)),
        velocity=rng.uniform(-1, 1, (k, d)),
        estimate=rng.uniform(-10, 10, (k, d)),
        desired=Desired(ref, rng.uniform(-3, 3, (k, d))),
        topology=Topology(NAMES, ADJ),
        pinning=[1.5, 0.0, 0.0, 0.0],
        gamma=1.7,
        l0=0.8,
        avoidance=False,
        duration=12.0,
        step=0.01,
        record_every=100,
    )
    run = simulate(cfg)
    exact = _closed_form(cfg, run.t)
    # RK4 at h = 0.01 on eigenvalues of size ~3: global error ~1e-8
    np.testing.assert_allclose(run.position, exact[:, 0], atol=1e-6)
    np.testing.assert_allclose(run.estimate, exact[:, 1], atol=1e-6)
    np.testing.assert_allclose(run.velocity, exact[:, 2], atol=1e-6)
    assert run.retries == 0 and run.evaluations == 4 * cfg.num_steps + 1


def test_recorded_control_is_the_law_at_the_recorded_state() -> None:
    rng = np.random.default_rng(3)
    ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    off = rng.uniform(-2, 2, (4, 2))
    cfg = ControlConfig(
        names=NAMES,
        position=rng.uniform(-5, 5, (4, 2)),
        desired=Desired(ref, off),
        topology=Topology(NAMES, ADJ),
        pinning=[2.0, 0, 0, 0],
        gamma=1.3,
        avoidance=False,
        duration=1.0,
        record_every=25,
    )
    run = simulate(cfg)
    lap = cfg.topology.laplacian() + np.diag(cfg.pinning)
    z = (run.estimate - run.desired) + cfg.gamma * (run.velocity - run.desired_velocity)
    expected = -np.einsum("kl,nld->nkd", lap, z)
    np.testing.assert_allclose(run.control, expected, atol=1e-12)


@pytest.mark.parametrize("clockwise", [False, True])
def test_leader_on_the_circle_stays_on_it_with_feedforward(clockwise: bool) -> None:
    circle = CircleReference(
        centre=(3.0, -2.0), radius=5.0, period=20.0, phase=0.4, clockwise=clockwise
    )
    p0, v0, _ = circle.at(0.0)
    base = dict(
        names=("lead",),
        position=[p0],
        velocity=[v0],
        desired=Desired(circle, [[0.0, 0.0]]),
        topology=Topology.complete(("lead",)),
        duration=20.0,
        step=0.01,
    )
    exact = simulate(ControlConfig(**base))
    assert np.abs(exact.tracking_error()).max() < 1e-6
    # without the acceleration feed-forward the pinned leader lags the turning reference
    lag = simulate(ControlConfig(**base, feedforward=[False]))
    assert np.abs(lag.tracking_error()).max() > 1e-2
