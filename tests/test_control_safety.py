"""Randomised trials: above the gain threshold and starting r apart, nobody comes closer than r."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
from dpcopt.control.law import gamma_threshold
from dpcopt.formation.topology import Topology

r, R = 1.0, 2.0


def _starts(k: int, d: int, rng: np.random.Generator, box: float) -> np.ndarray:
    while True:
        p = rng.uniform(0.0, box, (k, d))
        dist = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(k) * 1e9
        if dist.min() >= 1.05 * r:
            return p


def _swap_config(seed: int, k: int, d: int, *, avoidance: bool = True) -> ControlConfig:
    rng = np.random.default_rng(seed)
    names = tuple(f"v{i}" for i in range(k))
    a = np.zeros((k, k))
    for i in range(1, k):  # a spanning tree rooted at the leader, v0, plus random extra links
        a[i, rng.integers(0, i)] = rng.uniform(0.5, 1.5)
    extra = (rng.random((k, k)) < 0.4) & ~np.eye(k, dtype=bool)
    extra[0] = False
    a[extra] = rng.uniform(0.2, 1.0, extra.sum())
    pinning = np.zeros(k)
    pinning[0] = 1.0
    gamma = 1.2 * gamma_threshold(np.diag(a.sum(1)) - a + np.diag(pinning)) + 0.3
    start = _starts(k, d, rng, box=2.0 * r * k ** (1 / d) + r)
    goal = start[rng.permutation(k)]  # every agent heads for another one's start: encounters
    ref = PiecewiseLinearReference.waypoints([goal[0]], speed=1.0)
    return ControlConfig(
        names=names,
        position=start,
        velocity=rng.uniform(-1, 1, (k, d)),
        estimate=start
        + rng.uniform(-2, 2, d),  # a common estimation error keeps relative ones exact
        desired=Desired(ref, goal - goal[0]),
        topology=Topology(names, a),
        pinning=pinning,
        gamma=gamma,
        R=R,
        r=r,
        avoidance=avoidance,
        duration=12.0,
        step=0.01,
        record_every=50,
    )


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 100_000), k=st.integers(2, 5), d=st.sampled_from([2, 3]))
def test_no_separation_breach_above_the_threshold(seed: int, k: int, d: int) -> None:
    run = simulate(_swap_config(seed, k, d))
    assert run.breaches == 0
    assert run.guard_failures == 0
    assert run.min_distance_steps > r
    dist = np.linalg.norm(run.position[:, :, None] - run.position[:, None], axis=-1)
    dist[:, np.arange(k), np.arange(k)] = np.inf
    assert dist.min() > r


def test_the_same_trial_without_the_potential_breaches() -> None:
    # head-on swap of two agents: the monitors must see them pass through each other
    names = ("a", "b")
    ref = PiecewiseLinearReference.waypoints([(4.0, 0.0)], speed=1.0)
    base = dict(
        names=names,
        position=[[0.0, 0.0], [4.0, 0.0]],
        desired=Desired(ref, [[0.0, 0.0], [-4.0, 0.0]]),
        topology=Topology(names, [[0, 0], [1, 0]]),
        pinning=[1.0, 1.0],
        gamma=2.0,
        R=R,
        r=r,
        duration=15.0,
        step=0.01,
    )
    free = simulate(ControlConfig(**base, avoidance=False))
    assert free.breaches >= 1 and free.breach_time > 0 and free.min_distance_steps < r
    guarded = simulate(ControlConfig(**base))
    assert guarded.breaches == 0 and guarded.min_distance_steps > r
