"""``dpcopt simulate``: JSON keys, exit codes, outputs, plans."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from dpcopt.cli import main

SCENARIO = {
    "name": "tiny",
    "map": {"size": [10, 10]},
    "agents": [
        {"name": "lead", "start": [2, 2], "goal": [6, 2]},
        {"name": "f1", "start": [2, 5], "goal": [6, 5]},
    ],
    "control": {
        "duration": 3.0,
        "step": 0.02,
        "r": 0.8,
        "R": 1.6,
        "reference": {"waypoints": {"points": [[2.5, 2.5], [6.5, 2.5]], "speed": 1.0}},
        "offsets": {"f1": [0.0, 2.0]},
        "tracking_times": [0, 1, 3],
    },
}


def _write(tmp_path: Path, data=SCENARIO, name="s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_json_has_the_contract_keys(tmp_path: Path, capsys) -> None:
    code = main(["simulate", str(_write(tmp_path)), "--json", "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in (
        "min_distance",
        "min_distance_settled",
        "max_distance_settled",
        "approach_time",
        "breaches",
        "obstacle_breaches",
        "separation",
        "tracking_error",
    ):
        assert key in out
    assert out["separation"] == 0.8
    rows = out["tracking_error"]["f1"]
    assert [r[0] for r in rows] == [0.0, 1.0, 3.0] and len(rows[0]) == 3
    assert rows[0][1:] == pytest.approx([0.0, -1.0])  # desired (2.5, 4.5) minus start (2.5, 5.5)


def test_text_output_plot_and_animation(tmp_path: Path, capsys) -> None:
    png, gif = tmp_path / "run.png", tmp_path / "run.gif"
    code = main(
        ["simulate", str(_write(tmp_path)), "--plot", str(png), "--animate", str(gif), "-q"]
    )
    text = capsys.readouterr().out
    assert code == 0 and "approach time" in text and "tracking error" in text
    assert png.read_bytes()[:4] == b"\x89PNG" and gif.read_bytes()[:3] == b"GIF"


def test_never_overwrites_inputs_or_existing_files(tmp_path: Path, capsys) -> None:
    s = _write(tmp_path)
    before = s.read_text()
    assert main(["simulate", str(s), "--plot", str(s), "-q"]) == 2
    assert s.read_text() == before
    existing = tmp_path / "old.png"
    existing.write_text("mine")
    assert main(["simulate", str(s), "--plot", str(existing), "-q"]) == 2
    assert existing.read_text() == "mine"
    assert main(["simulate", str(s), "--animate", str(tmp_path / "a.mp4"), "-q"]) == 2
    assert "--animate" in capsys.readouterr().err


def test_bad_control_key_is_one_line_exit_2(tmp_path: Path, capsys) -> None:
    data = json.loads(json.dumps(SCENARIO))
    data["control"]["gamma"] = "fast"
    code = main(["simulate", str(_write(tmp_path, data)), "--json"])
    err = capsys.readouterr().err
    assert code == 2 and "control.gamma" in err and "s.yaml" in err and err.count("\n") == 1


def test_breach_gives_exit_1(tmp_path: Path, capsys) -> None:
    data = json.loads(json.dumps(SCENARIO))
    data["control"].update(avoidance=False, offsets={"f1": [0.0, 0.0]}, duration=10.0)
    code = main(["simulate", str(_write(tmp_path, data)), "--json", "-q"])
    assert code == 1 and json.loads(capsys.readouterr().out)["breaches"] >= 1


def test_plan_makes_the_leader_track_it(tmp_path: Path, capsys) -> None:
    plan = {
        "status": "optimal",
        "horizon": 3,
        "paths": {"lead": [[2, 2], [3, 2], [4, 2], [4, 3]], "f1": [[2, 5], [3, 5], [4, 5], [5, 5]]},
    }
    p = tmp_path / "plan.json"
    p.write_text(json.dumps(plan))
    data = json.loads(json.dumps(SCENARIO))
    data["control"] = {"r": 0.8, "R": 1.6, "plan": {"speed": 2.0}, "step": 0.02}
    code = main(["simulate", str(_write(tmp_path, data)), "--plan", str(p), "--json", "-q"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["plan"] == str(p)
    assert out["duration"] == pytest.approx(1.5 + 30.0)
    assert max(abs(v) for v in out["final_tracking_error"]["lead"]) < 1e-3
    bad = tmp_path / "bad.json"
    bad.write_text('{"paths": {"lead": [[0, 0]]}}')
    assert main(["simulate", str(_write(tmp_path, data)), "--plan", str(bad), "-q"]) == 2


def test_lq_adds_the_cost_of_eq_11(tmp_path: Path, capsys) -> None:
    code = main(["simulate", str(_write(tmp_path)), "--json", "--lq", "-q"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["lq_cost"] > 0 and out["lq_horizon"] == pytest.approx(3.0)


JUMP = {  # lead jumps 3 cells at t = 0 -> 1; otherwise a valid plan for SCENARIO
    "horizon": 4,
    "paths": {
        "lead": [[2, 2], [5, 2], [6, 2], [6, 2], [6, 2]],
        "f1": [[2, 5], [3, 5], [4, 5], [5, 5], [6, 5]],
    },
}


def _plan(tmp_path: Path, plan, name="plan.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(plan))
    return p


def test_an_invalid_plan_is_simulated_with_a_one_line_warning(tmp_path: Path, capsys) -> None:
    s, p = _write(tmp_path), _plan(tmp_path, JUMP)
    assert main(["validate", str(s), str(p)]) == 1  # the validator's own verdict
    capsys.readouterr()
    code = main(["simulate", str(s), "--plan", str(p), "--json", "-q"])
    out, err = capsys.readouterr()
    assert code == 0 and json.loads(out)["plan_valid"] is False
    assert err.count("\n") == 1 and "warning" in err and "invalid plan" in err
    assert "move: lead at t=0" in err and str(p) in err


def test_strict_refuses_an_invalid_plan_with_exit_1(tmp_path: Path, capsys) -> None:
    s, p = _write(tmp_path), _plan(tmp_path, JUMP)
    code = main(["simulate", str(s), "--plan", str(p), "--strict", "--json", "-q"])
    out, err = capsys.readouterr()
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "refused" in err and "move: lead at t=0" in err


def test_strict_accepts_a_valid_plan(tmp_path: Path, capsys) -> None:
    valid = json.loads(json.dumps(JUMP))
    valid["paths"]["lead"] = [[2, 2], [3, 2], [4, 2], [5, 2], [6, 2]]
    s, p = _write(tmp_path), _plan(tmp_path, valid)
    code = main(["simulate", str(s), "--plan", str(p), "--strict", "--json", "-q"])
    out, err = capsys.readouterr()
    assert code == 0 and json.loads(out)["plan_valid"] is True and err == ""


@pytest.mark.parametrize(
    "cell",
    [[float("nan"), 2], [float("inf"), 2], ["3", 2], [True, 2], [3.5, 2], 3, [3, 2, 0], None],
)
def test_a_malformed_plan_is_bad_input(tmp_path: Path, capsys, cell) -> None:
    bad = json.loads(json.dumps(JUMP))
    bad["paths"]["lead"][1] = cell
    s, p = _write(tmp_path), _plan(tmp_path, bad)
    code = main(["simulate", str(s), "--plan", str(p), "--strict", "-q"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "paths.lead" in err and str(p) in err
