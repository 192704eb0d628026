"""QA regressions: output files, bad values and plan files that once slipped past the CLI.

Each test is a real bug found by using the toolkit as a user would, kept as a regression test.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from dpcopt.cli import main

SCENARIO = (
    "map: {size: [5, 5]}\n"
    "agents:\n"
    "  - {name: a, start: [0, 0], goal: [4, 4]}\n"
    "  - {name: b, start: [4, 0], goal: [0, 4]}\n"
)
TOPOLOGY = "agents: [a, b, c, d]\nedges: [[a, b, 1], [b, c, 1], [c, d, 1], [d, a, 1]]\n"
USER_TEXT = "the user's own file\n"


def _one_clean_line(err: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err


def test_plot_without_suffix_does_not_replace_existing_png(write, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scenario = write("s.yaml", SCENARIO)
    (tmp_path / "fig.png").write_text(USER_TEXT)
    code = main(["solve", str(scenario), "-m", "independent", "-q", "--plot", "fig"])
    assert (tmp_path / "fig.png").read_bytes() == USER_TEXT.encode()
    assert code == 2


def test_plot_unsupported_suffix_is_bad_input(write, tmp_path, capsys):
    scenario = write("s.yaml", SCENARIO)
    code = main(
        ["solve", str(scenario), "-m", "independent", "-q", "--plot", str(tmp_path / "p.json")]
    )
    assert code == 2
    _one_clean_line(capsys.readouterr().err)


def test_simulate_plot_unsupported_suffix_is_bad_input(write, tmp_path, capsys):
    scenario = write("s.yaml", SCENARIO + "control: {duration: 1.0}\n")
    code = main(["simulate", str(scenario), "-q", "--plot", str(tmp_path / "p.json")])
    assert code == 2
    _one_clean_line(capsys.readouterr().err)


def test_out_and_plot_on_the_same_file_is_bad_input(write, tmp_path, capsys):
    scenario = write("s.yaml", SCENARIO)
    same = str(tmp_path / "same.json")
    code = main(["solve", str(scenario), "-m", "independent", "-q", "--out", same, "--plot", same])
    assert code == 2
    assert not Path(same).exists()


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc, a folder nobody can write to")
def test_unwritable_output_folder_is_bad_input(write, capsys):
    scenario = write("s.yaml", SCENARIO)
    code = main(["solve", str(scenario), "-m", "independent", "-q", "--out", "/proc/qa-plan.json"])
    assert code == 2
    _one_clean_line(capsys.readouterr().err)


def test_out_never_replaces_the_scenarios_map_file(write, tmp_path):
    grid = write("my.map", "type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    original = grid.read_bytes()
    scenario = write(
        "s.yaml",
        "map: {file: my.map}\nagents: [{name: a, start: [0, 0], goal: [2, 1]}]\n",
    )
    code = main(["solve", str(scenario), "-m", "independent", "-q", "--out", str(grid), "--force"])
    assert grid.read_bytes() == original
    assert code == 2


def test_stability_plot_does_not_replace_existing_file(write, tmp_path):
    topology = write("cycle.yaml", TOPOLOGY)
    figure = tmp_path / "eig.png"
    figure.write_text(USER_TEXT)
    code = main(["stability", "--topology", str(topology), "--plot", str(figure)])
    assert figure.read_bytes() == USER_TEXT.encode()
    assert code == 2


def test_time_limit_nan_is_bad_input(write, capsys):
    scenario = write("s.yaml", SCENARIO)
    code = main(["solve", str(scenario), "-m", "independent", "-q", "--time-limit", "nan"])
    assert code == 2
    _one_clean_line(capsys.readouterr().err)


def test_bad_horizon_message_names_the_value_once(write, capsys):
    scenario = write("s.yaml", SCENARIO)
    assert main(["solve", str(scenario), "-m", "independent", "-q", "--horizon", "-1"]) == 2
    err = capsys.readouterr().err
    _one_clean_line(err)
    assert err.count("(got") == 1, err


def _plan(write, cell) -> Path:
    paths = {
        "a": [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4], [4, 4], [4, 4]],
        "b": [[4, 0], [3, 1], [2, 2], [1, 3], [0, 4], [0, 4], [0, 4]],
    }
    paths["a"][1] = cell
    return write("plan.json", json.dumps({"horizon": 6, "paths": paths}))


def test_validate_rejects_boolean_cells(write):
    scenario = write("s.yaml", SCENARIO)
    assert main(["validate", str(scenario), str(_plan(write, [True, True]))]) != 0


def test_validate_huge_integer_cell_has_no_traceback(write, capsys):
    scenario = write("s.yaml", SCENARIO)
    code = main(["validate", str(scenario), str(_plan(write, [10**30, 1]))])
    assert code in (1, 2)
    assert "Traceback" not in capsys.readouterr().err
