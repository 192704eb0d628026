"""The front door chains methods; methods never call it (issue: layers only go down)."""

from __future__ import annotations

import pytest

import dpcopt
from dpcopt.errors import OptionError
from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.solve import _LOADED, CHAINS, register_method
from formulations.milp import solve_milp
from formulations.qp import solve_qp

SWAP = Scenario(
    grid=GridMap.empty(3, 2),
    agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (2, 0), (0, 0))),
    moves=4,
    cost="time",
    horizon=4,
    separation=1.0,
)


def test_defaults_still_name_a_method():
    assert dpcopt.method_options("milp")["warm_start"] == "dpc"
    assert dpcopt.method_options("qp")["start"] == "dpc"
    assert set(CHAINS) == {"milp", "qp"}


def test_a_method_called_directly_takes_plans_not_names():
    with pytest.raises(OptionError, match="warm_start"):
        solve_milp(SWAP, warm_start="dpc")
    with pytest.raises(OptionError, match="start"):
        solve_qp(SWAP, start="dpc")


def test_the_front_door_runs_the_named_method_first_and_passes_its_result(monkeypatch):
    seen = {}

    def starter(scenario, *, time_limit=None, progress=False):
        seen["starter_limit"] = time_limit
        return dpcopt.Outcome("unknown", horizon=scenario.horizon)

    def fake(scenario, *, time_limit=None, progress=False, warm_start="starter"):
        seen["warm_start"] = warm_start
        seen["time_limit"] = time_limit
        return dpcopt.Outcome("unknown", horizon=scenario.horizon)

    monkeypatch.setitem(CHAINS, "fake", ("warm_start", 0.25, True))
    register_method("starter", starter)
    register_method("fake", fake)
    try:
        dpcopt.solve(SWAP, method="fake", time_limit=8.0)
    finally:
        for name in ("fake", "starter"):
            dpcopt.METHODS.pop(name)
            _LOADED.pop(name, None)
    first = seen["warm_start"]
    assert isinstance(first, dpcopt.Result) and first.method == "starter"
    # the chained run was given at most a quarter of the limit; the main method what was left
    assert 0 < seen["starter_limit"] <= 2.0
    assert 0 < seen["time_limit"] <= 8.0


def test_milp_warm_start_from_a_named_method_and_its_note():
    r = dpcopt.solve(SWAP, method="milp", warm_start="independent")
    note = r.extra["warm_start"]
    assert r.status == "optimal" and r.cost == 6.0
    # independent's plan swaps through each other: invalid, so milp starts cold
    assert note["source"] == "independent" and note["used"] is False


def test_a_chained_option_cannot_name_a_chaining_method_or_nonsense():
    for method, key, value in (("milp", "warm_start", "qp"), ("qp", "start", "milp")):
        with pytest.raises(OptionError, match=key):
            dpcopt.solve(SWAP, method=method, **{key: value})
    with pytest.raises(OptionError, match="warm_start"):
        dpcopt.solve(SWAP, method="milp", warm_start="cbs")
