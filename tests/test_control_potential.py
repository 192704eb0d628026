"""The avoidance potential of eqs. (17)-(18), for agent pairs and obstacles."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.control import ControlConfig, Desired, Obstacles, PiecewiseLinearReference
from dpcopt.control.closed_loop import ClosedLoop
from dpcopt.control.dynamics import pack
from dpcopt.control.potential import potential, potential_gradient
from dpcopt.formation.topology import Topology

R, r = 3.0, 1.2


def _direction(d: int, seed: int) -> np.ndarray:
    v = np.random.default_rng(seed).normal(size=d)
    return v / np.linalg.norm(v)


def _numeric_gradient(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    g = np.zeros_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e.flat[i] = h
        g.flat[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(r * 1.05, R * 0.999), d=st.sampled_from([2, 3]), seed=st.integers(0, 999))
def test_gradient_matches_finite_differences(dist: float, d: int, seed: int) -> None:
    x = dist * _direction(d, seed)
    analytic = potential_gradient(x, R=R, r=r)
    numeric = _numeric_gradient(lambda y: float(potential(y, R=R, r=r)), x)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-7)


@settings(max_examples=30, deadline=None)
@given(dist=st.floats(R * (1 + 1e-9), 50 * R), d=st.sampled_from([2, 3]), seed=st.integers(0, 999))
def test_zero_beyond_the_detection_radius(dist: float, d: int, seed: int) -> None:
    x = dist * _direction(d, seed)
    assert float(potential(x, R=R, r=r)) == 0.0
    assert np.all(potential_gradient(x, R=R, r=r) == 0.0)


def test_closed_form_values_and_barrier() -> None:
    # V = ((s - R^2) / (s - r^2))^2 with s = 4: ((4 - 9) / (4 - 1.44))^2
    assert float(potential(np.array([2.0, 0.0]), R=R, r=r)) == pytest.approx((5 / 2.56) ** 2)
    assert float(potential(np.array([r * 1.0001, 0.0]), R=R, r=r)) > 1e6
    assert float(potential(np.array([r, 0.0]), R=R, r=r)) == np.inf
    assert np.all(np.isnan(potential_gradient(np.array([0.5, 0.0]), R=R, r=r)))
    # the force -grad pushes k away from l (x = eta_k - eta_l)
    x = np.array([2.0, 0.0])
    assert float(-potential_gradient(x, R=R, r=r) @ x) > 0
    with pytest.raises(ValueError):
        potential(x, R=1.0, r=2.0)


def _loop(est: np.ndarray, obstacles: Obstacles, oR: float, o_r: float) -> ClosedLoop:
    k, d = est.shape
    names = tuple(f"a{i}" for i in range(k))
    ref = PiecewiseLinearReference.waypoints([np.zeros(d)], speed=1.0)
    cfg = ControlConfig(
        names=names,
        position=est,
        desired=Desired(ref, np.zeros((k, d))),
        topology=Topology(names, np.zeros((k, k))),
        pinning=np.zeros(k),
        R=R,
        r=r,
        obstacle_R=oR,
        obstacle_r=o_r,
        obstacles=obstacles,
        duration=1.0,
    )
    loop = ClosedLoop(cfg)
    state = pack(est, np.zeros((k, d)), est)
    loop.begin_step(0.0, state)
    loop.lists.rebuild(est, est)
    return loop


def _energy(est: np.ndarray, obstacles: Obstacles, oR: float, o_r: float) -> float:
    k = len(est)
    total = 0.0
    for a in range(k):
        for b in range(a + 1, k):
            total += float(potential(est[a] - est[b], R=R, r=r))
    if len(obstacles):
        c = obstacles.clearance(est)
        total += float(np.sum(potential(c[..., None], R=oR, r=o_r)))
    return total


@pytest.mark.parametrize("d", [2, 3])
def test_closed_loop_force_is_minus_the_gradient_of_the_total_energy(d: int) -> None:
    # agents near each other and near a disc (or cylinder) and a box (or column)
    rng = np.random.default_rng(7 + d)
    obstacles = Obstacles.build(d, circles=[((0.0, 0.0), 1.0)], boxes=[((4.0, -1.0), (5.0, 1.0))])
    oR, o_r = 2.0, 0.4
    while True:
        est = rng.uniform(-2.5, 6.5, (5, d))
        clear = obstacles.clearance(est)
        diff = np.linalg.norm(est[:, None] - est[None], axis=-1) + np.eye(5) * 9
        if clear.min() > o_r * 1.2 and diff.min() > r * 1.2 and (clear < oR).sum() >= 2:
            if (diff < R).sum() >= 4:
                break
    loop = _loop(est, obstacles, oR, o_r)
    rate, ok = loop.rate(0.0, pack(est, np.zeros_like(est), est))
    assert ok
    numeric = _numeric_gradient(lambda y: _energy(y, obstacles, oR, o_r), est)
    np.testing.assert_allclose(rate[2], -numeric, rtol=1e-5, atol=1e-6)


def test_barrier_flag_when_a_stage_is_inside() -> None:
    est = np.array([[0.0, 0.0], [0.9 * r, 0.0]])
    loop = _loop(np.array([[0.0, 0.0], [2.0, 0.0]]), Obstacles.build(2), 2.0, 0.5)
    _, ok = loop.rate(0.0, pack(est, np.zeros_like(est), est))
    assert not ok


def test_obstacle_clearance_signs() -> None:
    obs = Obstacles.build(
        3, circles=[((0.0, 0.0), 1.0), ((5.0, 5.0, 5.0), 2.0)], boxes=[((10.0, 10.0), (12.0, 11.0))]
    )
    pts = np.array([[0.0, 3.0, 100.0], [5.0, 5.0, 8.0], [11.0, 10.5, -50.0]])
    c = obs.clearance(pts)
    # a 2-coordinate disc in 3-D is a vertical cylinder; a 3-coordinate one is a ball
    assert c[0, 0] == pytest.approx(2.0)
    assert c[1, 1] == pytest.approx(1.0)
    assert c[2, 2] == pytest.approx(-0.5)  # inside the column, 0.5 m from its nearest face
