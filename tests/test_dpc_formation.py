"""DPC's formation machinery: slots, their prices, slotted placement and the crowd of a repair.

- :func:`~dpcopt.dpc.formation.formation_slots` walks every agent along its
  start-to-goal line in step, never faster than one move per step;
- :func:`~dpcopt.dpc.formation.slot_prices` and
  :func:`~dpcopt.dpc.repair.close_agents` equal plain loops;
- a slotted prioritized pass and a slotted re-insertion give each agent the
  cheapest path (move costs plus slot prices) that violates nothing against
  the agents placed before it, found by enumerating every path of tiny
  instances;
- a block formation under communication constraints, whose plain
  prioritized start is not valid, gets a valid plan from the start stage.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_dpc_scale import _all_paths, _setup, penalty_model_for, tiny_scenarios

from dpcopt.dpc import solve_dpc
from dpcopt.dpc.formation import FORMATION_PRICE, formation_slots, slot_prices
from dpcopt.dpc.loop import path_costs
from dpcopt.dpc.penalties import pair_violations, penalty_model
from dpcopt.dpc.repair import close_agents, replan_group
from dpcopt.dpc.start import prioritized_paths, priority_order
from dpcopt.graph import time_expanded_graphs
from dpcopt.independent import infeasibility_reason
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan


def block_formation(cols: int, rows: int, size: int, seed: int, density: float) -> Scenario:
    """``cols x rows`` vehicles (spacing 2) crossing a ``size`` map corner to corner.

    Random obstacles of ``density`` outside the open start and goal areas;
    communication ``pi = 4`` on a comb (rows chained, the first column
    chained), separation 1 along the motion, 8 moves, distance cost: the
    ``formation`` case of ``benchmarks/bench_dpc_scale.py``, small.
    """
    rng = np.random.default_rng(seed)
    free = rng.random((size, size)) >= density
    w, h = 2 * (cols - 1), 2 * (rows - 1)
    gx, gy = size - 2 - w, size - 2 - h
    free[: h + 3, : w + 3] = True
    free[gy - 1 : gy + h + 2, gx - 1 : gx + w + 2] = True
    agents, pairs = [], []
    for r in range(rows):
        for c in range(cols):
            k = r * cols + c
            agents.append(Agent(f"v{k}", (1 + 2 * c, 1 + 2 * r), (gx + 2 * c, gy + 2 * r)))
            if c:
                pairs.append((k - 1, k))
        if r:
            pairs.append(((r - 1) * cols, r * cols))
    return Scenario(
        grid=GridMap(free),
        agents=tuple(agents),
        moves=8,
        cost="distance",
        separation=1.0,
        separation_check="motion",
        communication=(CommunicationWindow(0, None, tuple(pairs), 4.0),),
    )


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 5),
    st.integers(0, 60),
    st.integers(0, 2**31 - 1),
)
def test_formation_slots_walk_each_line_in_step(k, horizon, seed):
    rng = np.random.default_rng(seed)
    starts, goals = rng.integers(0, 9, (k, 2)), rng.integers(0, 9, (k, 2))
    s = Scenario(grid=GridMap.empty(9, 9), agents=(Agent("a", (0, 0), (0, 0)),))
    slots = formation_slots(penalty_model(s, horizon), starts, goals)
    assert slots.shape == (k, horizon + 1, 2)
    np.testing.assert_allclose(slots[:, 0], starts)
    # Never faster than one move per step, each agent at the same fraction of its line.
    assert (np.abs(np.diff(slots, axis=1)).max(initial=0.0)) <= 1 + 1e-9
    line = (goals - starts).astype(float)
    moving = (line != 0).any(axis=1)
    assume(moving.any())
    rel = slots - starts[:, None]
    frac = (rel * line[:, None]).sum(axis=2) / (line**2).sum(axis=1)[:, None].clip(min=1)
    # On its own line, the moving agents all at the same fraction, never going back.
    np.testing.assert_allclose(rel, frac[:, :, None] * line[:, None], atol=1e-9)
    np.testing.assert_allclose(frac[moving], np.broadcast_to(frac[moving][0], frac[moving].shape))
    assert np.all(np.diff(frac[moving][0]) >= -1e-12) and frac.max() <= 1 + 1e-12
    if horizon >= np.abs(line).max(initial=0) + 1:
        # The reference arrives before the horizon's end (room for stragglers).
        np.testing.assert_allclose(slots[:, -1], goals)


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 6), st.integers(1, 6), st.integers(0, 6), st.integers(0, 2**31 - 1))
def test_slot_prices_equal_a_loop(w, h, horizon, seed):
    s = Scenario(grid=GridMap.empty(w, h), agents=(Agent("a", (0, 0), (0, 0)),))
    model = penalty_model(s, horizon)
    slot = np.random.default_rng(seed).uniform(-1, 7, (horizon + 1, 2))
    got = slot_prices(model, slot)
    for t in range(horizon + 1):
        for v, (x, y) in enumerate(model.graph.cells):
            expected = FORMATION_PRICE * np.hypot(x - slot[t, 0], y - slot[t, 1])
            assert got[t, v] == pytest.approx(expected)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.integers(1, 5), st.floats(0.5, 4.0), st.integers(0, 2**31 - 1))
def test_close_agents_equal_a_loop(k_all, horizon, radius, seed):
    rng = np.random.default_rng(seed)
    cells = rng.integers(0, 6, (k_all, horizon + 1, 2))
    k = int(rng.integers(k_all))
    steps = np.flatnonzero(rng.random(horizon + 1) < 0.5)
    expected = [
        l
        for l in range(k_all)
        if l != k and any(np.hypot(*(cells[l, t] - cells[k, t])) <= radius for t in steps)
    ]
    assert close_agents(cells, k, steps, radius).tolist() == expected


def _priced_cost(ctx, plan, k, nodes, slots):
    move = path_costs(ctx.model, nodes[None], plan.goals[k : k + 1], ctx.rule)[0]
    return move + slot_prices(ctx.model, slots[k])[np.arange(len(nodes)), nodes].sum()


def _cheapest_valid_priced(ctx, plan, k, placed, slots):
    """Brute force: the least move cost plus slot price of ``k``'s paths valid against ``placed``."""
    best, rows = np.inf, [*placed, k]
    sub = penalty_model_for(ctx, rows)
    for p in _all_paths(ctx.tegs[k]):
        cells = plan.cells[rows].copy()
        cells[-1] = ctx.model.graph.cells[p]
        if not pair_violations(sub, cells, rows=np.array([len(rows) - 1])).any():
            best = min(best, _priced_cost(ctx, plan, k, p, slots))
    return best


def _slots(ctx, plan, seed):
    """Formation slots, or (odd seeds) random ones: prices that pull paths off their cheapest."""
    if seed % 2 == 0:
        return formation_slots(ctx.model, plan.cells[:, 0], ctx.model.graph.cells[plan.goals])
    g = ctx.model.graph
    size = (plan.nodes.shape[0], ctx.model.horizon + 1, 2)
    return np.random.default_rng(seed).uniform(0, max(g.cells.max(), 1), size)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios(), st.integers(0, 2**31 - 1))
def test_slotted_pass_is_each_agents_cheapest_valid_priced_path(scenario, seed):
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, plan = _setup(scenario, scenario.horizon)
    slots = _slots(ctx, plan, seed)
    order = priority_order(ctx.lower, np.random.default_rng(1), ctx.model.partners)
    reference = plan.copy()
    prioritized_paths(ctx, plan, order, slots=slots)
    checked = 0
    for i, k in enumerate(order):
        reference.set_agent(int(k), plan.nodes[k])
        placed = [int(j) for j in order[:i]]
        best = _cheapest_valid_priced(ctx, reference, int(k), placed, slots)
        if np.isfinite(best):
            sub = penalty_model_for(ctx, [*placed, int(k)])
            rows = np.array([*placed, int(k)])
            assert not pair_violations(sub, plan.cells[rows], rows=np.array([i])).any()
            assert _priced_cost(ctx, plan, int(k), plan.nodes[k], slots) == pytest.approx(best)
            checked += 1
    assume(checked > 0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios(), st.integers(0, 2), st.integers(0, 2**31 - 1))
def test_slotted_reinsertion_is_the_cheapest_valid_priced_path(scenario, k, seed):
    assume(k < scenario.num_agents)
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, plan = _setup(scenario, scenario.horizon)
    slots = _slots(ctx, plan, seed)
    others = [j for j in range(scenario.num_agents) if j != k]
    best = _cheapest_valid_priced(ctx, plan, k, others, slots)
    assume(np.isfinite(best))
    trial = replan_group(ctx, plan, np.array([k]), jitter=False, slots=slots)
    assert _priced_cost(ctx, trial, k, trial.nodes[k], slots) == pytest.approx(best)
    assert not pair_violations(ctx.model, trial.cells, rows=np.array([k])).any()
    assert np.array_equal(trial.nodes[others], plan.nodes[others])


def test_a_small_formation_gets_a_valid_plan_from_the_start():
    # 12 vehicles, 6 x 2, across a 20 x 20 map with 20 % obstacles.
    s = block_formation(6, 2, 20, seed=2, density=0.2)
    out = solve_dpc(s, start="prioritized", seed=0, max_iterations=60, bound=False)
    starts = [h for h in out.extra["history"] if h["phase"] == "start"]
    # The plain prioritized start at the first horizon is not valid: the formation has to work.
    assert not starts[0]["valid"]
    assert any(h["valid"] for h in starts)
    check = validate_plan(s, out.paths, horizon=out.horizon)
    assert out.status in ("feasible", "optimal") and check.valid, [str(v) for v in check.violations]
