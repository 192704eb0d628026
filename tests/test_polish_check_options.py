"""A suite's bad option value for dpcopt's own methods is bad input at load (exit 2, one line).

``dpcopt.solve.check_options`` makes, without a scenario, the checks every
solve makes first; the suite loader calls it. The agreement test runs the
same bad values through ``dpcopt.solve`` on a tiny scenario: both must name
the same option, so the check cannot drift from what solving rejects.
"""

from __future__ import annotations

import pytest
import yaml
from conftest import EXAMPLES

import dpcopt
from dpcopt.bench.suite import load_suite
from dpcopt.cli import main
from dpcopt.errors import OptionError
from dpcopt.scenario import Agent, GridMap, Scenario
from dpcopt.solve import METHODS, _method, check_options, method_options

TINY = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),), horizon=3)

BAD = [
    ("dpc", "step", -1.0),
    ("dpc", "update", "gauss"),
    ("dpc", "max_iterations", 2.5),
    ("dpc", "inertia", 1.0),
    ("dpc", "improve", "yes"),
    ("dpc", "max_extensions", -1),
    ("dpc", "execution", "gossip"),
    ("dpc", "loss", 0.2),  # only with execution=distributed
    ("dpc", "horizon", -2),
    ("dpc", "start", "random"),
    ("milp", "mip_gap", 2.0),
    ("milp", "strategy", "greedy"),
    ("milp", "interface", "gurobi"),
    ("milp", "warm_start", "qp"),
    ("lp", "interface", "simplex"),
    ("lp", "horizon", True),
    ("qp", "clearance", 0.5),
    ("qp", "sides", 2),
    ("qp", "smooth_weight", -1.0),
    ("qp", "start", "milp"),
    ("independent", "time_limit", 0),
    ("independent", "progress", "no"),
]


FRONT_DOOR = {"time_limit", "progress", "warm_start", "start"}  # judged by dpcopt.solve itself


@pytest.mark.parametrize(("method", "key", "value"), BAD)
def test_check_options_names_what_solving_rejects(method, key, value):
    with pytest.raises(OptionError) as checked:
        check_options(method, {key: value})
    assert checked.value.key == key
    with pytest.raises(OptionError) as solved:
        dpcopt.solve(TINY, method=method, **{key: value})
    assert str(solved.value) == str(checked.value)
    if key not in FRONT_DOOR:
        # the method function itself, past the front door, rejects the value the same way
        func = _method(method)
        with pytest.raises(OptionError) as direct:
            func(TINY, **{key: value})
        assert direct.value.key == key
        if key != "horizon":  # the front door words its horizon check as the scenario's
            assert str(direct.value) == str(checked.value)


@pytest.mark.parametrize("method", list(METHODS))
def test_the_defaults_pass(method):
    check_options(method, method_options(method))
    check_options(method, {})


def test_start_horizon_with_a_horizon_is_refused_without_a_scenario():
    with pytest.raises(OptionError, match="horizon is fixed") as err:
        check_options("dpc", {"horizon": 5, "start_horizon": 3})
    assert err.value.key == "start_horizon"


def test_a_method_registered_without_a_check_is_checked_by_its_signature():
    from dpcopt.result import Outcome
    from dpcopt.solve import _LOADED, OPTION_CHECKS, register_method

    def lazy(scenario, *, time_limit=None, progress=False, effort=1):
        return Outcome("unknown", message="did not try")

    seen = []
    register_method("lazy", lazy, check=lambda options: seen.append(dict(options)))
    try:
        check_options("lazy", {"effort": 3})
        assert seen == [{"time_limit": None, "progress": False, "effort": 3}]
        with pytest.raises(OptionError, match="unknown option"):
            check_options("lazy", {"effort2": 3})
        register_method("lazy", lazy)  # re-registered without a check: none is kept
        assert "lazy" not in OPTION_CHECKS
        check_options("lazy", {"effort": -3})
    finally:
        METHODS.pop("lazy", None), _LOADED.pop("lazy", None), OPTION_CHECKS.pop("lazy", None)


def _suite(tmp_path, methods):
    data = {
        "name": "s",
        "scenarios": [{"files": [str(EXAMPLES / "crossing-8x8.yaml")]}],
        "methods": methods,
    }
    p = tmp_path / "suite.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("entry", "key", "shown"),
    [
        ({"method": "lp", "options": {"interface": "simplex"}}, "options.interface", "'simplex'"),
        ({"method": "dpc", "options": {"step": -0.5}}, "options.step", "-0.5"),
        ({"method": "milp", "options": {"warm_start": "qp"}}, "options.warm_start", "'qp'"),
        ({"method": "qp", "options": {"clearance": 0}}, "options.clearance", "0"),
    ],
)
def test_a_bad_value_is_exit_2_naming_file_key_and_value(tmp_path, capsys, entry, key, shown):
    suite = _suite(tmp_path, ["independent", entry])
    code = main(["bench", str(suite), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith(f"{suite}: methods[1].{key}:") or f"{suite}: methods[1].{key}:" in err
    assert f"(got {shown})" in err, err
    assert not (tmp_path / "out" / "results").exists() or not any(
        (tmp_path / "out" / "results").iterdir()
    )


def test_good_values_load(tmp_path):
    suite = load_suite(
        _suite(tmp_path, [{"method": "dpc", "options": {"step": 0.5, "update": "synchronous"}}])
    )
    assert suite.methods[0].options == {"step": 0.5, "update": "synchronous"}
