"""The one plan value type: :class:`dpcopt.plan.Plan` from every representation."""

from __future__ import annotations

import json

import numpy as np
import pytest

import dpcopt
from dpcopt.errors import OptionError, PlanError
from dpcopt.plan import Plan
from dpcopt.plan_io import read_plan
from dpcopt.scenario import Agent, GridMap, Scenario

S = Scenario(
    grid=GridMap.empty(3, 2),
    agents=(Agent("a", (0, 0), (2, 0)), Agent("b", (0, 1), (2, 1))),
    horizon=2,
)
CELLS = {"a": [[0, 0], [1, 0], [2, 0]], "b": [[0, 1], [1, 1], [2, 1]]}


def test_every_representation_gives_the_same_plan():
    result = dpcopt.solve(S, method="independent")
    forms = [
        CELLS,
        {"b": CELLS["b"], "a": CELLS["a"]},  # mapping order does not matter
        np.array([CELLS["a"], CELLS["b"]]),
        [CELLS["a"], CELLS["b"]],
        np.array([CELLS["a"], CELLS["b"]], dtype=float),  # integral floats
        result,
    ]
    plans = [Plan.from_any(S, f) for f in forms]
    assert all(p == plans[0] for p in plans)
    assert Plan.from_any(S, plans[0]) is plans[0]
    assert plans[0].to_mapping() == CELLS and plans[0].horizon == 2
    assert dict(plans[0]).keys() == {"a", "b"} and plans[0]["b"].tolist() == CELLS["b"]


def test_a_plan_is_read_only():
    p = Plan.from_any(S, CELLS)
    with pytest.raises(ValueError):
        p.array[0, 0, 0] = 5
    with pytest.raises(AttributeError):
        p.names = ("x", "y")  # type: ignore[misc]


@pytest.mark.parametrize(
    ("obj", "key", "words"),
    [
        ({"a": CELLS["a"]}, "paths.b", "missing path"),
        ({**CELLS, "c": CELLS["a"]}, "paths.c", "not in the scenario"),
        ({"a": CELLS["a"], "b": CELLS["b"][:2]}, "paths.b", "cells like the other"),
        ({"a": [[0, 0.5]], "b": [[0, 1]]}, "paths.a", "integer cells"),
        ({"a": [], "b": [[0, 1]]}, "paths.a", "non-empty"),
        ([[[0, 0]]], "paths", "shape (2, tau + 1, 2)"),
        (np.full((2, 3, 2), 0.5), "paths", "integer cells"),
        ("dpc", "paths", "expected a plan"),
    ],
)
def test_bad_plans_name_key_and_value(obj, key, words):
    with pytest.raises(PlanError) as info:
        Plan.from_any(S, obj)
    assert info.value.key == key and words in str(info.value)


def test_a_result_without_a_plan_and_an_option_error():
    empty = dpcopt.Result("unknown", "dpc", None, None, None, 0.0, None, None)
    with pytest.raises(PlanError, match="holds no plan"):
        Plan.from_any(S, empty)
    with pytest.raises(OptionError) as info:
        Plan.from_any(S, {"a": CELLS["a"]}, key="warm_start", error=OptionError)
    assert info.value.key == "warm_start.b"


def test_read_plan_checks_agents_and_horizon(tmp_path):
    p = tmp_path / "plan.json"
    p.write_text(json.dumps({"horizon": 2, "paths": CELLS}))
    assert read_plan(p, S) == Plan.from_any(S, CELLS)
    p.write_text(json.dumps({"horizon": 3, "paths": CELLS}))
    with pytest.raises(PlanError) as info:
        read_plan(p, S)
    assert info.value.file == str(p) and info.value.key == "horizon"
    p.write_text(json.dumps({"paths": {"a": CELLS["a"]}}))
    with pytest.raises(PlanError, match="missing path") as info:
        read_plan(p, S)
    assert info.value.file == str(p)


def test_padded_waits_at_the_last_cell():
    p = Plan.from_any(S, CELLS).padded(4)
    assert p.horizon == 4 and p["a"].tolist()[-3:] == [[2, 0]] * 3
