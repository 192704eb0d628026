"""DPC's large-neighbourhood search (:mod:`dpcopt.dpc.lns`) against brute force and the validator.

- the replanning step is exact: one agent replanned with the others fixed gets
  the cheapest path violating nothing, found here by enumerating every path of
  tiny instances; a group is put back member by member, each by its cheapest
  path against the fixed agents and the members already back; the budget
  gives up exactly when no cheaper group exists;
- every plan the search accepts validates (the independent validator checks
  each one as it is recorded), and its cost never rises;
- through :func:`dpcopt.dpc.solve_dpc`: every returned plan validates and the
  anytime cost never rises, whichever ``improve_by``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_dpc_properties import small_scenarios

from dpcopt.deadline import Deadline
from dpcopt.dpc import lns, solve_dpc
from dpcopt.dpc.lns import neighbourhood_search, reinsert_group
from dpcopt.dpc.loop import Context, TeamPaths, path_costs
from dpcopt.dpc.options import Settings
from dpcopt.dpc.penalties import pair_violations, penalty_model
from dpcopt.errors import OptionError
from dpcopt.graph import default_horizon, time_expanded_graphs
from dpcopt.independent import independent_paths, infeasibility_reason
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.validate import validate_plan

SETTINGS = Settings(
    max_iterations=10,
    update="sequential",
    increment="constant",
    step=0.25,
    scope="both",
    avoid=1e-3,
    jitter=0.0,
    inertia=0.5,
    improve=True,
    max_improve_sweeps=5,
    seed=0,
    patience=10,
    start="both",
    repair_avoid=10.0,
    improve_by="lns",
    lns_patience=30,
)


class _Checked(Context):
    """A context that validates every plan it records (the independent validator)."""

    scenario: Scenario | None = None

    def record(self, plan, violation, weights, phase, replanned):
        check = validate_plan(self.scenario, plan.cells, horizon=self.model.horizon)
        assert check.valid, [str(v) for v in check.violations]
        assert check.cost == pytest.approx(plan.cost)
        super().record(plan, violation, weights, phase, replanned)


def _context(scenario: Scenario, horizon: int, cls=Context, seed: int = 0):
    tegs = time_expanded_graphs(scenario, horizon)
    alone, lower = independent_paths(scenario, tegs)
    model = penalty_model(scenario, horizon)
    ctx = cls(
        model, tegs, scenario.cost, lower, SETTINGS, Deadline(None), np.random.default_rng(seed)
    )
    return ctx, model.graph.nodes(alone)


def _random_paths(ctx: Context, rng: np.random.Generator, starts: np.ndarray) -> np.ndarray:
    """Random walks (legal moves, waits included) from each agent's start."""
    nb = ctx.model.graph.neighbors
    nodes = np.empty((len(starts), ctx.model.horizon + 1), dtype=np.int64)
    nodes[:, 0] = starts
    for t in range(ctx.model.horizon):
        for a in range(len(starts)):
            legal = nb[nodes[a, t]][nb[nodes[a, t]] >= 0]
            nodes[a, t + 1] = rng.choice(legal)
    return nodes


def _all_paths(teg):
    """Every start-goal node path of a time-expanded graph (tiny graphs only)."""
    paths = [[teg.start]]
    for t in range(teg.horizon):
        paths = [
            [*p, int(v)]
            for p in paths
            for v in teg.graph.neighbors[p[-1]]
            if v >= 0 and teg.reach[t + 1, v]
        ]
    return [np.array(p) for p in paths if p[-1] == teg.goal]


def _cheapest_valid(ctx: Context, plan: TeamPaths, k: int, fixed: list[int]) -> float:
    """Brute force: the cheapest path of ``k`` violating nothing against the agents ``fixed``."""
    best = np.inf
    rows = np.array([*fixed, k])
    for p in _all_paths(ctx.tegs[k]):
        cells = plan.cells.copy()
        cells[k] = ctx.model.graph.cells[p]
        v = pair_violations(ctx.model, cells, rows=np.array([k]))[0]
        if not v[rows[:-1]].any():
            best = min(best, path_costs(ctx.model, p[None], plan.goals[k : k + 1], ctx.rule)[0])
    return float(best)


@st.composite
def tiny_scenarios(draw, agents=(2, 3)):
    """2-3 agents on at most 4x3 cells, horizons 2-5: every path can be enumerated."""
    s = draw(small_scenarios())
    w, h = min(s.grid.width, 4), min(s.grid.height, 3)
    free = s.grid.free[:h, :w].copy()
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    k = draw(st.sampled_from(agents))
    assume(len(cells) >= k)
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    starts = [cells[i] for i in rng.choice(len(cells), size=k, replace=False)]
    goals = [cells[i] for i in rng.choice(len(cells), size=k, replace=False)]
    pi = draw(st.sampled_from([None, 2.0]))
    return Scenario(
        grid=GridMap(free),
        agents=tuple(Agent(f"a{i}", starts[i], goals[i]) for i in range(k)),
        moves=s.moves,
        cost=s.cost,
        separation=s.separation,
        separation_check=s.separation_check,
        communication=(CommunicationWindow(0, None, ((0, 1),), pi),) if pi else (),
        horizon=draw(st.integers(2, 5)),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tiny_scenarios(), st.integers(0, 2**31 - 1))
def test_replanning_one_agent_finds_its_cheapest_valid_path(scenario, seed):
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, _ = _context(scenario, scenario.horizon)
    rng = np.random.default_rng(seed)
    starts = ctx.model.graph.nodes(scenario.starts)
    goals = ctx.model.graph.nodes(scenario.goals)
    plan = TeamPaths(ctx.model, _random_paths(ctx, rng, starts), goals, scenario.cost)
    k = int(rng.integers(scenario.num_agents))
    others = [j for j in range(scenario.num_agents) if j != k]
    best = _cheapest_valid(ctx, plan, k, others)
    out = reinsert_group(ctx, plan, np.array([k]), jitter=False)
    assert (out.nodes is None) == (not np.isfinite(best))
    assume(out.nodes is not None)
    assert out.costs[0] == pytest.approx(best)
    cells = plan.cells.copy()
    cells[k] = ctx.model.graph.cells[out.nodes[0]]
    assert not pair_violations(ctx.model, cells, rows=np.array([k])).any()
    # The budget is a strict bound: at the best cost nothing pays, just above it the best does.
    assert reinsert_group(ctx, plan, np.array([k]), budget=best, jitter=False).nodes is None
    again = reinsert_group(ctx, plan, np.array([k]), budget=best + 0.5, jitter=False)
    assert again.costs[0] == pytest.approx(best)


# Random paths of 3 agents are often unsolvable for the first agent: the assume()s
# filter many examples, on purpose (those cases assert nothing).
@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(tiny_scenarios(agents=(3,)), st.integers(0, 2**31 - 1))
def test_a_group_goes_back_member_by_member_each_by_its_cheapest_valid_path(scenario, seed):
    tegs = time_expanded_graphs(scenario, scenario.horizon)
    assume(infeasibility_reason(scenario, tegs) is None)
    ctx, _ = _context(scenario, scenario.horizon)
    rng = np.random.default_rng(seed)
    starts = ctx.model.graph.nodes(scenario.starts)
    goals = ctx.model.graph.nodes(scenario.goals)
    plan = TeamPaths(ctx.model, _random_paths(ctx, rng, starts), goals, scenario.cost)
    first, second = (int(j) for j in rng.choice(3, size=2, replace=False))
    fixed = 3 - first - second
    found: dict[int, object] = {}
    search = lns._search

    def spy(ctx, table, cells, hard, j, a, jitter):
        found[j] = search(ctx, table, cells, hard, j, a, jitter)  # the last search of j counts
        return found[j]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lns, "_search", spy)
        out = reinsert_group(
            ctx, plan, np.array(sorted([first, second])), jitter=False, first=first
        )
    best_first = _cheapest_valid(ctx, plan, first, [fixed])
    assert (found[first] is None) == (not np.isfinite(best_first))
    assume(found[first] is not None)
    assert found[first][1] == pytest.approx(best_first)
    trial = TeamPaths(ctx.model, plan.nodes, goals, scenario.cost)
    trial.set_agent(first, found[first][0])
    best_second = _cheapest_valid(ctx, trial, second, [fixed, first])
    assert (found[second] is None) == (not np.isfinite(best_second))
    assert (out.nodes is None) == (found[second] is None)
    assume(out.nodes is not None)
    assert out.costs.tolist() == [
        pytest.approx(best_first if j == first else best_second) for j in sorted([first, second])
    ]


def _add_waits(plan: TeamPaths, rng: np.random.Generator) -> None:
    """Make agents wait at their start where the plan stays valid (a worse plan to improve)."""
    for k in rng.permutation(len(plan.nodes)).tolist():
        w = int(rng.integers(1, 4))
        path = plan.nodes[k]
        if w >= len(path) or not (path[-w - 1 :] == path[-1]).all():
            continue  # shifted, the path would not end at the goal
        old = path.copy()
        plan.set_agent(k, np.concatenate([np.repeat(old[:1], w), old[:-w]]))
        if pair_violations(plan.model, plan.cells, rows=np.array([k])).any():
            plan.set_agent(k, old)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.integers(0, 50))
def test_every_plan_the_search_accepts_validates_and_the_cost_never_rises(scenario, seed):
    first = solve_dpc(scenario, improve=False, seed=seed, max_iterations=40, patience=10)
    assume(first.status in ("feasible", "optimal"))
    ctx, own = _context(scenario, first.horizon, cls=_Checked, seed=seed)
    ctx.scenario = scenario
    goals = ctx.model.graph.nodes(scenario.goals)
    plan = TeamPaths(ctx.model, ctx.model.graph.nodes(first.paths), goals, scenario.cost)
    _add_waits(plan, np.random.default_rng(seed))
    assume(plan.cost > ctx.lower.sum())  # something to improve
    before = plan.cost
    neighbourhood_search(ctx, plan, 0.0, own, patience=20)
    costs = [h["cost"] for h in ctx.history]
    assert all(b < a for a, b in itertools.pairwise([before, *costs]))
    assert all(h["phase"] == "lns" and h["valid"] for h in ctx.history)
    check = validate_plan(scenario, plan.cells, horizon=first.horizon)
    assert check.valid and check.cost == pytest.approx(plan.cost) and plan.cost <= before


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenarios(), st.sampled_from(["lns", "both", "sweeps"]), st.integers(0, 50))
def test_solve_dpc_plans_validate_and_the_anytime_cost_never_rises(scenario, improve_by, seed):
    out = solve_dpc(
        scenario, improve_by=improve_by, seed=seed, max_iterations=40, patience=10, max_extensions=1
    )
    assume(out.status != "infeasible")
    history = out.extra["history"]
    best = [h["best_cost"] for h in history if h["best_cost"] is not None]
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(best))
    check = validate_plan(scenario, out.paths, horizon=out.horizon)
    if out.status in ("feasible", "optimal"):
        assert check.valid, [str(v) for v in check.violations]
        assert best[-1] == pytest.approx(check.cost)
        assert all(h["valid"] for h in history if h["phase"] == "lns")
    else:
        assert not check.valid
    if improve_by == "sweeps":
        assert out.extra["lns_improvements"] == 0


def test_the_search_takes_back_needless_waits_down_to_the_bound():
    # Three agents in rows of their own (never in each other's way), two made to wait.
    s = Scenario(
        grid=GridMap.empty(6, 5),
        moves=4,
        cost="time",
        separation=1.0,
        separation_check="steps",
        agents=tuple(Agent(f"a{y}", (0, y), (5, y)) for y in (0, 2, 4)),
    )
    tau = default_horizon(s)
    ctx, own = _context(s, tau, cls=_Checked)
    ctx.scenario = s
    late = own.copy()
    late[:2] = np.concatenate([own[:2, :1], own[:2, :1], own[:2, :-2]], axis=1)
    plan = TeamPaths(ctx.model, late, ctx.model.graph.nodes(s.goals), s.cost)
    assert not pair_violations(ctx.model, plan.cells).any() and plan.cost == 19.0
    neighbourhood_search(ctx, plan, 0.0, own, patience=50)
    assert plan.cost == ctx.lower.sum() == 15.0
    assert ctx.history[-1]["best_cost"] == 15.0


@pytest.mark.parametrize(
    "key, value", [("improve_by", "anneal"), ("improve_by", True), ("lns_patience", 0)]
)
def test_bad_lns_options_are_rejected(key, value):
    s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), moves=4)
    with pytest.raises(OptionError, match=key):
        solve_dpc(s, **{key: value})
