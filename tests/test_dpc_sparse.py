"""DPC's sparse stores against the dense references they replace (issue 13, memory).

- :func:`dpcopt.dpc.conflicts.team_violations` (a spatial hash per step) finds
  exactly the entries of the dense :func:`dpcopt.dpc.penalties.pair_violations`;
- :class:`dpcopt.dpc.weights.PairWeights` grows exactly as the dense
  :func:`dpcopt.dpc.weights.increment_weights`, for every rule and scope;
- the sparse communication limits equal :meth:`Scenario.communication_limits`;
- the kernel's incremental layer masks equal :meth:`TimeExpandedGraph.mask`;
- the blocked :func:`dpcopt.bounds.conflicting_pairs` equals one block;
- plans DPC returns with the sparse stores validate, in the paper's plain
  iteration and the default stages.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_dpc_properties import small_scenarios

import dpcopt.bounds as bounds
from dpcopt.dpc import solve_dpc
from dpcopt.dpc.conflicts import team_violations
from dpcopt.dpc.penalties import pair_violations, penalty_model
from dpcopt.dpc.weights import INCREMENT_RULES, SCOPES, PairWeights, increment_weights
from dpcopt.graph import grid_graph, time_expanded_graphs
from dpcopt.independent import infeasibility_reason
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan


@st.composite
def crowded_plans(draw):
    """A scenario and random legal paths of several agents on a small map (many encounters)."""
    width, height = draw(st.integers(1, 6)), draw(st.integers(1, 5))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    free = rng.random((height, width)) > draw(st.sampled_from([0.0, 0.2]))
    cells = [(x, y) for y in range(height) for x in range(width) if free[y, x]]
    k = draw(st.integers(1, 7))
    assume(len(cells) >= k)
    picks = rng.choice(len(cells), size=k, replace=False)
    agents = tuple(Agent(f"a{i}", cells[j], cells[j]) for i, j in enumerate(picks))
    r = draw(st.sampled_from([0.0, 0.5, 1.0, 1.0, 1.5, 2.5]))
    windows = []
    for _ in range(draw(st.integers(0, 2))):
        pairs = tuple(
            (int(a), int(b))
            for a, b in zip(rng.integers(0, k, size=3), rng.integers(0, k, size=3))
            if a != b
        )
        first = draw(st.integers(0, 3))
        last = draw(st.sampled_from([None, first, first + 2]))
        if pairs:
            pi = r + draw(st.sampled_from([0.0, 0.5, 2.0]))
            windows.append(CommunicationWindow(first, last, pairs, pi))
    windows.sort(key=lambda w: w.first)
    try:
        s = Scenario(
            grid=GridMap(free),
            agents=agents,
            moves=draw(st.sampled_from([4, 8])),
            separation=r,
            separation_check=draw(st.sampled_from(["motion", "steps"])),
            communication=tuple(windows),
        )
    except ValueError:  # e.g. a start that breaks a communication window
        assume(False)
    horizon = draw(st.integers(0, 6))
    graph = grid_graph(s.grid, s.moves)
    nodes = np.empty((k, horizon + 1), dtype=np.int64)
    nodes[:, 0] = graph.nodes(s.starts)
    for t in range(horizon):
        for a in range(k):
            options = graph.neighbors[nodes[a, t]]
            nodes[a, t + 1] = rng.choice(options[options >= 0])
    return s, horizon, graph.cells[nodes]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded_plans())
def test_sparse_violations_equal_the_dense_array(case):
    s, horizon, cells = case
    model = penalty_model(s, horizon)
    dense = pair_violations(model, cells)
    sparse = team_violations(model, cells)
    assert np.array_equal(sparse.dense(), dense)
    assert np.all(sparse.k < sparse.l)
    assert sparse.total == np.float64(dense.sum() / 2.0) or np.isclose(
        sparse.total, dense.sum() / 2.0, rtol=1e-12, atol=1e-12
    )
    assert sparse.num_pairs == int(np.count_nonzero(np.triu(dense.any(axis=2), 1)))
    assert sparse.agents().tolist() == np.flatnonzero(dense.any(axis=(1, 2))).tolist()
    for k in range(s.num_agents):
        assert sparse.partners(k).tolist() == np.flatnonzero(dense[k].any(axis=1)).tolist()


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded_plans())
def test_sparse_communication_limits_equal_the_dense_table(case):
    s, horizon, _ = case
    dense = np.transpose(s.communication_limits(horizon), (1, 2, 0))
    model = penalty_model(s, horizon)
    k_all = s.num_agents
    assert model.num_agents == k_all
    for k in range(k_all):
        assert (
            model.partners[k].tolist() == np.flatnonzero(np.isfinite(dense[k]).any(axis=1)).tolist()
        )
        for l in range(k_all):
            assert np.array_equal(model.limit(k, l), dense[k, l])


@st.composite
def violation_sequences(draw):
    k = draw(st.integers(2, 5))
    horizon = draw(st.integers(0, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    out = []
    for _ in range(draw(st.integers(1, 5))):
        upper = np.triu(np.ones((k, k)), 1)[:, :, None]  # pairs k < l, every step
        v = upper * rng.random((k, k, horizon + 1)) * (rng.random((k, k, horizon + 1)) < 0.3)
        out.append(v + np.transpose(v, (1, 0, 2)))
    return out


@settings(max_examples=150, deadline=None)
@given(
    violation_sequences(),
    st.sampled_from(INCREMENT_RULES),
    st.sampled_from(SCOPES),
    st.sampled_from([0.25, 1.0, 0.1]),
)
def test_sparse_weights_grow_as_the_dense_array(sequence, rule, scope, step):
    from dpcopt.dpc.conflicts import PairViolations

    k_all, steps = sequence[0].shape[0], sequence[0].shape[2]
    dense = np.zeros((k_all, k_all, steps))
    sparse = PairWeights(k_all, steps - 1)
    for v in sequence:
        dense = increment_weights(dense, v, rule=rule, step=step, scope=scope)
        k, l, t = np.nonzero(v)  # sorted by (k, l, t)
        once = k < l
        k, l, t = k[once], l[once], t[once]
        sparse.grow(
            PairViolations(k_all, steps - 1, k, l, t, v[k, l, t]), rule=rule, step=step, scope=scope
        )
        assert np.array_equal(sparse.dense(), dense)
        assert sparse.max() == (float(dense.max()) if dense.size else 0.0)
        for a in range(k_all):
            assert np.array_equal(sparse.row(a), dense[a])
            assert sparse.neighbours(a).tolist() == np.flatnonzero(dense[a].any(axis=1)).tolist()
    assert np.array_equal(PairWeights.from_dense(dense).dense(), dense)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios())
def test_incremental_masks_and_first_steps_match_the_dense_table(scenario):
    tegs = time_expanded_graphs(scenario)
    for teg in tegs:
        got = [m.copy() for m in teg.masks(teg.horizon)]
        assert all(np.array_equal(m, teg.mask(t)) for t, m in zip(range(1, teg.horizon + 1), got))
        column = teg.reach[:, teg.goal]  # after the masks: reach caches a dense table
        expected = int(np.argmax(column)) if column.any() else None
        assert teg.first_step(teg.goal) == expected


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded_plans())
def test_blocked_conflicting_pairs_equal_one_block(case):
    s, horizon, cells = case
    whole = bounds.conflicting_pairs(s, cells, horizon)
    old = bounds._CHUNK
    try:
        bounds._CHUNK = 1  # one agent per block
        blocked = bounds.conflicting_pairs(s, cells, horizon)
    finally:
        bounds._CHUNK = old
    assert blocked == whole
    # the pairs it names are those the dense hinges see (up to the validator's tolerance)
    dense = pair_violations(penalty_model(s, horizon), cells)
    strong = {tuple(p) for p in np.argwhere(np.triu((dense > 1e-6).any(axis=2), 1)).tolist()}
    assert strong <= set(whole)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.sampled_from(["independent", "both"]))
def test_plans_with_sparse_weights_validate(scenario, start):
    tau = scenario.horizon
    if tau is not None:
        assume(infeasibility_reason(scenario, time_expanded_graphs(scenario, tau)) is None)
    out = solve_dpc(scenario, start=start, max_iterations=30, max_improve_sweeps=2, bound=False)
    assume(out.status in ("optimal", "feasible"))
    names = scenario.agent_names
    check = validate_plan(
        scenario, {n: out.paths[k].tolist() for k, n in enumerate(names)}, horizon=out.horizon
    )
    assert check.valid, check.violations
    assert check.cost == np.float64(sum(out.extra["agent_costs"])) or np.isclose(
        check.cost, sum(out.extra["agent_costs"])
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(crowded_plans())
def test_sparse_stores_answer_the_dense_arrays_questions(case):
    """The array operations older callers use on ``V`` and ``W`` give the dense answers."""
    from dpcopt.dpc.conflicts import PairViolations

    s, horizon, cells = case
    model = penalty_model(s, horizon)
    dense = pair_violations(model, cells)
    sparse = team_violations(model, cells)
    assert np.array_equal(PairViolations.from_dense(dense).dense(), dense)
    assert sparse.any() == bool(dense.any())
    assert np.array_equal(sparse.any(axis=2), dense.any(axis=2))
    assert np.array_equal(sparse.any(axis=(1, 2)), dense.any(axis=(1, 2)))
    weights = PairWeights(s.num_agents, horizon).grow(
        sparse, rule="constant", step=0.5, scope="both"
    )
    grown = increment_weights(np.zeros_like(dense), dense, rule="constant", step=0.5, scope="both")
    for k in range(s.num_agents):
        assert np.array_equal(sparse[k], dense[k])
        assert np.array_equal(weights[k], grown[k])
