"""``lp`` keeps its time limit through the stages HiGHS cannot interrupt.

The model build stops between its stages, and a model whose hand-over to
HiGHS (about as long as its build) would outlast the deadline is not handed
over: both give ``unknown`` with the independent bound, and no timing is
asserted.
"""

from __future__ import annotations

import dataclasses

import pytest

import dpcopt
import formulations.lp as lp
from dpcopt.deadline import Deadline, TimeLimitReached
from dpcopt.scenario import Agent, GridMap, Scenario
from formulations.model import build_model

SCENARIO = Scenario(
    grid=GridMap.from_rows(["......", ".@@...", "......"]),
    agents=(Agent("a", (0, 0), (5, 2)), Agent("b", (5, 0), (0, 2)), Agent("c", (0, 2), (5, 0))),
    horizon=8,
    separation=1.0,
)


def _alone() -> float:
    return dpcopt.solve(SCENARIO, method="independent").lower_bound


def test_an_expired_deadline_stops_the_build():
    with pytest.raises(TimeLimitReached, match="model building"):
        build_model(SCENARIO, 8, deadline=Deadline(0.0))
    assert build_model(SCENARIO, 8, deadline=Deadline(None)).num_binary > 0


def test_out_of_time_while_building_is_unknown_with_the_independent_bound(monkeypatch):
    def expired_build(scenario, tau, *, deadline):
        return build_model(scenario, tau, deadline=Deadline(0.0))

    monkeypatch.setattr(lp, "build_model", expired_build)
    out = lp.solve_lp(SCENARIO, time_limit=60)
    assert out.status == "unknown" and out.bound_source == "independent"
    assert out.lower_bound == _alone() and "model building" in out.message


def test_a_model_too_slow_to_hand_over_is_not_handed_over(monkeypatch):
    def slow_build(scenario, tau, *, deadline):
        model = build_model(scenario, tau, deadline=deadline)
        return dataclasses.replace(model, build_time=1e6)  # as if it took 11 days

    def no_highs(*args, **kwargs):
        raise AssertionError("HiGHS must not be called when the hand-over cannot end in time")

    monkeypatch.setattr(lp, "build_model", slow_build)
    monkeypatch.setattr(lp, "run_highs", no_highs)
    out = lp.solve_lp(SCENARIO, time_limit=60)
    assert out.status == "unknown" and out.bound_source == "independent"
    assert out.lower_bound == _alone() and "passing the model" in out.message
    assert out.extra["model"]["variables"] > 0


def test_without_a_limit_the_same_scenario_is_solved():
    r = dpcopt.solve(SCENARIO, method="lp")
    assert r.status in ("optimal", "unknown") and r.lower_bound >= _alone() - 1e-9
    if r.paths is not None:
        check = dpcopt.validate.validate_plan(SCENARIO, r.paths)
        assert not check.violations and check.cost == pytest.approx(r.cost)


@pytest.mark.parametrize("strategy", ["budget", "direct"])
def test_milp_stops_when_a_build_runs_out_of_time(monkeypatch, strategy):
    import formulations.search as search

    seen = []

    def out_of_time(*args, deadline, **kwargs):
        seen.append(deadline)
        raise TimeLimitReached("time limit of 60 s reached during model building (arcs)")

    monkeypatch.setattr(search, "build_model", out_of_time)
    r = dpcopt.solve(
        SCENARIO, method="milp", time_limit=60, warm_start=None, strategy=strategy, joint=False
    )  # joint=False: the joint searches would settle it before any model is built
    assert seen and all(d is not None for d in seen)  # every build is given the deadline
    assert r.status == "unknown" and r.paths is None and "time limit" in r.message
    assert r.lower_bound >= _alone() - 1e-9
