"""The front door: method table, options, honesty of statuses, the JSON contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import EXAMPLES

import dpcopt
from dpcopt.cli.common import exit_code
from dpcopt.errors import OptionError
from dpcopt.result import Outcome
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario
from dpcopt.solve import register_method

CONTRACT_KEYS = {
    "status",
    "method",
    "cost",
    "lower_bound",
    "gap",
    "solve_time",
    "horizon",
    "paths",
    "violations",
}


def test_unknown_method_and_options_are_rejected_with_the_valid_ones():
    s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    with pytest.raises(OptionError, match="independent"):
        dpcopt.solve(s, method="astar")
    with pytest.raises(OptionError, match="time_limit") as info:
        dpcopt.solve(s, method="independent", colour="red")
    assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
    with pytest.raises(OptionError, match="seconds"):
        dpcopt.solve(s, method="independent", time_limit=-1)


def test_independent_is_optimal_when_valid_and_a_bound_when_not():
    free = Scenario(
        grid=GridMap.empty(5, 3), agents=(Agent("a", (0, 0), (4, 0)), Agent("b", (0, 2), (4, 2)))
    )
    r = dpcopt.solve(free, method="independent")
    assert (
        r.status == "optimal" and r.cost == pytest.approx(8.0) and r.gap == 0.0 and not r.violations
    )
    # Head-on in a corridor: the independent plan collides; its cost is still a lower bound.
    corridor = Scenario(
        grid=GridMap.empty(5, 1),
        agents=(Agent("a", (0, 0), (4, 0)), Agent("b", (4, 0), (0, 0))),
        separation=1.0,
    )
    r = dpcopt.solve(corridor, method="independent")
    assert r.status == "unknown" and r.violations and r.lower_bound == pytest.approx(8.0)
    assert exit_code(r) == 1 and "validator rejected" in r.message


def test_an_invalid_plan_is_never_feasible():
    s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=2)

    def liar(scenario, *, time_limit=None, progress=False):
        return Outcome(
            "optimal", paths=np.array([[[0, 0], [2, 0], [2, 0]]]), horizon=2
        )  # jumps two cells

    register_method("liar", liar)
    try:
        r = dpcopt.solve(s, method="liar")
    finally:
        dpcopt.METHODS.pop("liar")
    assert r.status == "unknown" and any(v.kind == "move" for v in r.violations)


def test_result_serialises_to_the_contract():
    s = dpcopt.load_scenario(EXAMPLES / "crossing-8x8.yaml")
    r = dpcopt.solve(s, method="independent")
    d = json.loads(r.to_json())
    assert CONTRACT_KEYS <= set(d) <= CONTRACT_KEYS | {"message", "bound_source"}
    assert d["bound_source"] == "independent"
    assert d["method"] == "independent" and d["horizon"] == 14
    assert set(d["paths"]) == set(s.agent_names)
    assert all(len(p) == 15 for p in d["paths"].values())
    for v in d["violations"]:
        assert {"kind", "agents", "step", "value", "bound"} <= set(v)


def test_communication_breaks_the_independent_plan_of_a_chain():
    # The pair must stay in range until step 3 only (in range at the ends: not provably
    # infeasible up front); under the time rule "a" moves at once, so it is 3+ away at step 3.
    s = Scenario(
        grid=GridMap.empty(6, 3),
        agents=(Agent("a", (0, 0), (5, 0)), Agent("b", (0, 2), (0, 2))),
        cost="time",
        communication=(
            CommunicationWindow(0, 3, ((0, 1),), 3.0),
            CommunicationWindow(4, 6, (), 3.0),
        ),
        horizon=6,
    )
    r = dpcopt.solve(s, method="independent")
    assert r.status == "unknown"
    assert {v.kind for v in r.violations} == {"communication"}


def test_an_optimal_claim_and_its_bound_agree():
    # A claim of optimality with a solver's safety margin reads gap 0, bound = cost;
    # a claim with a real gap is not optimal.
    s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),), horizon=3)
    plan = np.array([[[0, 0], [1, 0], [2, 0], [3, 0]]])

    def claim(bound):
        def method(scenario, *, time_limit=None, progress=False):
            return Outcome("optimal", paths=plan, lower_bound=bound, horizon=3)

        return method

    for bound, status, reported in [(3.0 - 1e-7, "optimal", 3.0), (2.5, "feasible", 2.5)]:
        register_method("claim", claim(bound))
        try:
            r = dpcopt.solve(s, method="claim")
        finally:
            dpcopt.METHODS.pop("claim")
        assert (r.status, r.lower_bound) == (status, reported)
        assert r.gap == (0.0 if status == "optimal" else pytest.approx(0.5 / 3))
