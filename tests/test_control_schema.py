"""One schema for the control: section: docs, defaults, code-level errors, every command."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from dpcopt.cli import main
from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference
from dpcopt.control_schema import (
    CONFIG_ATTRIBUTES,
    CONTROL_KEYS,
    check_control_section,
    markdown_table,
    read_control,
)
from dpcopt.errors import InputError
from dpcopt.formation.topology import Topology

DOCS = Path(__file__).resolve().parents[1] / "docs" / "control.md"
BEGIN = "<!-- generated from dpcopt.control_schema: begin -->\n"
END = "<!-- generated from dpcopt.control_schema: end -->"


def test_docs_table_is_the_generated_one() -> None:
    text = DOCS.read_text(encoding="utf-8")
    assert BEGIN in text and END in text, "docs/control.md lost its generated-table markers"
    documented = text.split(BEGIN, 1)[1].split(END, 1)[0]
    assert documented == markdown_table(), (
        "docs/control.md's key table differs from dpcopt.control_schema; regenerate it with"
        " markdown_table()"
    )
    for key in CONTROL_KEYS:
        assert f"| `{key}` |" in documented


def _config(**kw) -> ControlConfig:
    ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    base = dict(
        names=("a", "b"),
        position=[[0.0, 0.0], [5.0, 0.0]],
        desired=Desired(ref, [[0.0, 0.0], [5.0, 0.0]]),
        topology=Topology.complete(("a", "b")),
    )
    return ControlConfig(**{**base, **kw})


def test_code_defaults_are_the_file_defaults() -> None:
    cfg = _config()
    values = read_control({}, agents=("a", "b"))
    for name in CONFIG_ATTRIBUTES:
        want = values[name]
        got = getattr(cfg, name)
        assert (list(got) if name == "tracking_times" else got) == want, name


@pytest.mark.parametrize(
    ("kw", "error", "attribute"),
    [
        ({"gamma": "fast"}, TypeError, "gamma"),
        ({"step": 0}, ValueError, "step"),
        ({"r": 2.0, "R": 1.5}, ValueError, "r"),
        ({"duration": 1.005}, ValueError, "duration"),
        ({"record_every": 0}, ValueError, "record_every"),
        ({"leader": 5}, ValueError, "leader"),
        ({"position": [[0.0, 0.0], [0.5, 0.0]]}, ValueError, "position"),
    ],
)
def test_code_errors_name_the_attribute_not_a_file_key(kw, error, attribute) -> None:
    with pytest.raises(error) as info:
        _config(**kw)
    assert not isinstance(info.value, InputError)
    assert str(info.value).startswith(f"{attribute}: "), str(info.value)
    assert "control." not in str(info.value)


@pytest.mark.parametrize(
    ("control", "key", "value"),
    [
        ({"stepp": 0.01}, "control.stepp", "'stepp'"),
        ({"step": 0}, "control.step", "0"),
        ({"reference": {"circle": {"centre": [0, 0], "radius": 0, "period": 1}}},
         "control.reference.circle.radius", "0"),
        ({"offsets": {"zed": [0, 0]}}, "control.offsets.zed", "'zed'"),
        ({"topology": {"edges": [["b", "zed"]]}}, "control.topology.edges[0][1]", "'zed'"),
        ({"plan": {"speed": 1, "step_time": 2}}, "control.plan.step_time", "2"),
        ({"r": 2, "R": 1}, "control.r", "2"),
    ],
)  # fmt: skip
def test_load_time_check_names_file_key_and_value(control, key, value) -> None:
    with pytest.raises(InputError) as info:
        check_control_section(control, file="s.yaml", agents=("a", "b"))
    assert info.value.file == "s.yaml" and info.value.key == key
    assert f"(got {value}" in str(info.value)


def test_a_plan_may_lengthen_the_run_past_the_load_time_default() -> None:
    # no duration: a plan may make the run longer than 350 s, so the loader lets it be
    check_control_section({"tracking_times": [0, 400]}, agents=("a", "b"))
    with pytest.raises(InputError, match="after the end"):
        read_control({"tracking_times": [0, 400]}, agents=("a", "b"))
    assert read_control({}, plan_steps=10, agents=("a",))["duration"] == pytest.approx(40.0)


SCENARIO = {
    "map": {"size": [6, 6]},
    "agents": [
        {"name": "a", "start": [0, 0], "goal": [3, 0]},
        {"name": "b", "start": [0, 3], "goal": [3, 3]},
    ],
}
PLAN = {
    "status": "feasible",
    "horizon": 3,
    "paths": {"a": [[0, 0], [1, 0], [2, 0], [3, 0]], "b": [[0, 3], [1, 3], [2, 3], [3, 3]]},
}


@pytest.mark.parametrize("command", ["solve", "show", "validate", "simulate"])
@pytest.mark.parametrize(
    ("control", "key", "value"),
    [({"stepp": 0.01}, "control.stepp", "stepp"), ({"step": 0}, "control.step", "0")],
)
def test_every_command_rejects_a_bad_control_section(
    tmp_path: Path, capsys, command, control, key, value
) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump({**SCENARIO, "control": control}))
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(PLAN))
    argv = {
        "solve": ["solve", str(scenario), "-q"],
        "show": ["show", str(scenario)],
        "validate": ["validate", str(scenario), str(plan)],
        "simulate": ["simulate", str(scenario), "-q"],
    }[command]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert str(scenario) in err and key in err and value in err


def test_the_same_scenario_with_a_good_section_is_accepted(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump({**SCENARIO, "control": {"step": 0.02, "duration": 1.0}}))
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(PLAN))
    assert main(["validate", str(scenario), str(plan)]) == 0
    assert main(["show", str(scenario)]) == 0


def test_a_missing_topology_file_is_found_at_load_time(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "s.yaml"
    control = {"topology": {"file": "nope.yaml"}}
    scenario.write_text(yaml.safe_dump({**SCENARIO, "control": control}))
    assert main(["show", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert "control.topology.file" in err and "file not found" in err and "nope.yaml" in err
    (tmp_path / "nope.yaml").write_text(
        yaml.safe_dump({"agents": ["a", "b"], "edges": [["b", "a"]]})
    )
    assert main(["show", str(scenario)]) == 0
