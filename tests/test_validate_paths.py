"""The validator on malformed input: violations, never a crash; and reading plan files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dpcopt.errors import InputError, PlanError
from dpcopt.plan_io import _plan_data, read_plan_json
from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.validate import PlanCheck, Violation, validate_plan


@pytest.fixture
def two() -> Scenario:
    agents = (Agent("a", (0, 0), (2, 0)), Agent("b", (0, 2), (2, 2)))
    return Scenario(grid=GridMap.empty(3, 3), agents=agents, horizon=2, separation=1.0)


GOOD = {"a": [[0, 0], [1, 0], [2, 0]], "b": [[0, 2], [1, 2], [2, 2]]}


def test_missing_and_unknown_agents(two):
    check = validate_plan(two, {"a": GOOD["a"], "zed": GOOD["b"]})
    assert check.violations == (
        Violation("missing_agent", ("b",), None, None, None),
        Violation("unknown_agent", ("zed",), None, None, None),
    )
    assert check.cost is None and check.cost_distance is None


def test_wrong_length_is_reported_and_the_path_still_checked_on_its_own(two):
    check = validate_plan(two, {"a": [[0, 0], [1, 0], [2, 0], [2, 0]], "b": [[0, 2], [1, 1]]})
    assert check.violations == (
        Violation("length", ("a",), None, 4, 3),
        Violation("length", ("b",), None, 2, 3),
        Violation("goal", ("b",), 1, 2**0.5, 0.0),
    )
    assert check.cost is None and check.horizon == 2


def test_stated_horizon_that_differs_from_the_scenario(two):
    check = validate_plan(two, GOOD, horizon=5)
    assert check.violations == (Violation("length", (), None, 5, 2),)
    assert check.horizon == 2
    assert "plan horizon 5, scenario horizon 2" in str(check.violations[0])


def test_horizon_inferred_from_the_most_common_length():
    agents = (Agent("a", (0, 0), (2, 0)), Agent("b", (0, 2), (2, 2)), Agent("c", (0, 1), (1, 1)))
    s = Scenario(grid=GridMap.empty(3, 3), agents=agents)
    plan = dict(GOOD, c=[[0, 1], [1, 1]])
    check = validate_plan(s, plan)
    assert check.horizon == 2
    assert check.violations == (Violation("length", ("c",), None, 2, 3),)
    assert validate_plan(s, plan, horizon=1).horizon == 1


def test_malformed_cells_are_malformed_violations_at_their_step(two):
    plan = {"a": [[0, 0], [1.5, 0], "x"], "b": [[0, 2], [1, 2, 3], [True, 2]]}
    check = validate_plan(two, plan)
    assert check.violations == (
        Violation("malformed", ("a",), 1, None, None),
        Violation("malformed", ("a",), 2, None, None),
        Violation("malformed", ("b",), 1, None, None),
        Violation("malformed", ("b",), 2, None, None),
    )
    assert "not [x, y] of two integers" in str(check.violations[0])
    assert check.cost is None


@pytest.mark.parametrize("path", ["abc", 7, None, {"x": 1}])
def test_a_path_that_is_not_a_list(two, path):
    check = validate_plan(two, {"a": GOOD["a"], "b": path})
    assert check.violations == (Violation("malformed", ("b",), None, None, None),)


def test_integral_floats_and_numpy_cells_are_cells(two):
    plan = {
        "a": np.array(GOOD["a"], dtype=float),
        "b": [np.array(c, dtype=np.int32) for c in GOOD["b"]],
    }
    assert validate_plan(two, plan).valid


def test_sequence_and_array_input_with_extra_or_missing_paths(two):
    assert validate_plan(two, [GOOD["a"], GOOD["b"]]).valid
    check = validate_plan(two, np.array([GOOD["a"], GOOD["b"], GOOD["b"]]))
    assert check.violations == (Violation("unknown_agent", ("#2",), None, None, None),)
    check = validate_plan(two, np.array([GOOD["a"]]))
    assert check.violations == (Violation("missing_agent", ("b",), None, None, None),)
    assert validate_plan(two, [[], GOOD["b"]]).violations == (
        Violation("length", ("a",), None, 0, 3),
    )


def test_programming_errors_raise(two):
    with pytest.raises(TypeError, match="paths"):
        validate_plan(two, 42)
    with pytest.raises(TypeError, match="scenario"):
        validate_plan({"grid": None}, GOOD)
    with pytest.raises(ValueError, match="horizon"):
        validate_plan(two, GOOD, horizon=-1)


def test_violation_and_plancheck_are_validated_values():
    with pytest.raises(ValueError, match="one of"):
        Violation("collision", ("a",))
    with pytest.raises(TypeError, match="tuple of names"):
        Violation("goal", "ab")
    with pytest.raises(TypeError, match="step"):
        Violation("goal", ("a",), 1.5)
    v = Violation("separation", ["a", "b"], np.int64(3), np.float64(0.5), 1)
    assert v.agents == ("a", "b") and type(v.step) is int and v.bound == 1.0
    assert json.loads(json.dumps(v.to_dict())) == {
        "kind": "separation",
        "agents": ["a", "b"],
        "step": 3,
        "value": 0.5,
        "bound": 1.0,
    }
    with pytest.raises(TypeError, match="Violation"):
        PlanCheck(violations=("x",), horizon=1, cost=None, cost_distance=None, cost_time=None)
    with pytest.raises(ValueError, match="one of"):
        PlanCheck((), 1, 0.0, 0.0, 0.0).of_kind("nope")


# -- plan files ----------------------------------------------------------------------
def write(tmp_path, text, name="plan.json"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_read_plan_round_trip(tmp_path, two):
    p = write(
        tmp_path, json.dumps({"status": "optimal", "horizon": 2, "paths": GOOD, "violations": []})
    )
    plan = read_plan_json(p)
    assert plan == {"paths": GOOD, "horizon": 2}
    assert validate_plan(two, plan["paths"], horizon=plan["horizon"]).valid


def test_read_plan_list_of_paths_with_a_scenario(tmp_path, two):
    p = write(tmp_path, json.dumps({"paths": [GOOD["a"], GOOD["b"], GOOD["a"]]}))
    plan = read_plan_json(p, two)
    assert list(plan["paths"]) == ["a", "b", "#2"]
    with pytest.raises(PlanError, match="paths"):
        read_plan_json(p)


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("{not json", "file", "JSON syntax error at line 1"),
        ("[1, 2]", "(top level)", "expected a JSON object"),
        ('{"horizon": 3}', "paths", "missing key"),
        ('{"status": "infeasible", "paths": null}', "paths", "no paths (status 'infeasible')"),
        ('{"paths": "abc"}', "paths", "expected an object"),
        ('{"paths": {}, "horizon": -1}', "horizon", "non-negative integer"),
        ('{"paths": {}, "horizon": 2.5}', "horizon", "non-negative integer"),
        ('{"paths": {}, "horizon": true}', "horizon", "non-negative integer"),
    ],
)
def test_read_plan_bad_files_name_file_key_and_value(tmp_path, text, key, words):
    p = write(tmp_path, text)
    with pytest.raises(PlanError) as info:
        read_plan_json(p)
    err = info.value
    assert isinstance(err, InputError)
    assert err.file == str(p) and err.key == key and words in str(err)
    assert "\n" not in str(err)


def test_read_plan_missing_file_and_directory(tmp_path):
    with pytest.raises(PlanError, match="file not found"):
        read_plan_json(tmp_path / "nope.json")
    with pytest.raises(PlanError, match="directory"):
        read_plan_json(tmp_path)


def test_plan_data_keeps_only_paths_and_horizon():
    assert _plan_data({"paths": {"a": []}, "cost": 3, "horizon": None}) == {
        "paths": {"a": []},
        "horizon": None,
    }
