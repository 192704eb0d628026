"""``dpcopt compare``: rows, gaps to the best proved bound, JSON, plot, bad input."""

from __future__ import annotations

import json

import pytest

import dpcopt.compare as compare
from dpcopt.cli import main
from dpcopt.scenario import Agent, GridMap, Scenario

SCENARIO = """\
name: pocket
map: {rows: ["@.@", "..."]}
moves: 4
cost: time
horizon: 4
agents:
  - {name: a, start: [1, 1], goal: [1, 1]}
  - {name: b, start: [0, 1], goal: [2, 1]}
constraints: {separation: 1, separation_check: steps}
"""


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_rows_and_gaps(write, capsys):
    path = write("pocket.yaml", SCENARIO)
    code, out, _ = _run(capsys, "compare", str(path), "--methods", "independent,lp,milp", "--json")
    assert code == 0
    data = json.loads(out)
    rows = {r["method"]: r for r in data["rows"]}
    assert list(rows) == ["independent", "lp", "milp"]
    # a must leave its goal for b: 2 + 2; alone they would cost 0 + 2
    assert rows["milp"]["status"] == "optimal" and rows["milp"]["cost"] == 4.0
    assert rows["independent"]["lower_bound"] == 2.0
    assert data["best_bound"] == 4.0 and data["best_bound_method"] in ("milp", "lp")
    assert rows["milp"]["gap_to_best"] == 0.0
    assert rows["independent"]["gap_to_best"] is None  # its plan is not valid
    assert data["horizon"] == 4


def test_table_and_plot(write, capsys, tmp_path):
    path = write("pocket.yaml", SCENARIO)
    plot = tmp_path / "gaps.png"
    code, out, err = _run(
        capsys, "compare", str(path), "--methods", "independent,milp", "--plot", str(plot)
    )
    assert code == 0
    assert out.splitlines()[0].split()[:3] == ["method", "status", "cost"]
    assert "best proved bound at horizon 4: 4.0000 (milp)" in out
    assert "running milp" in err
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("methods", ["independent,cbs", "milp,milp", ","])
def test_bad_methods_exit_2_with_one_line(write, capsys, methods):
    path = write("pocket.yaml", SCENARIO)
    code, out, err = _run(capsys, "compare", str(path), "--methods", methods, "--quiet")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--methods" in err


def test_energy_column_with_the_qp_bound(write, capsys):
    from formulations.qp import plan_energy

    s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),), horizon=3)
    c = compare.compare_methods(s, ["independent", "milp"], energy=True)
    for row in c.rows:
        assert row.energy == pytest.approx(3.0)  # three unit steps
    # the straight line at constant speed is a plan, so the relaxation's bound is exact here
    assert c.energy_bound == pytest.approx(3.0, abs=1e-6)
    assert "energy" in compare.comparison_table(c).splitlines()[0]
    assert plan_energy(s, {"a": [[0, 0], [1, 0], [2, 0], [3, 0]]}) == pytest.approx(3.0)
    path = write("pocket.yaml", SCENARIO)
    code, out, _ = _run(capsys, "compare", str(path), "--methods", "independent", "--energy")
    assert code == 1 and "energy bound (qp)" in out  # independent's plan is not valid here


def test_gaps_plot_starts_at_zero_and_its_legend_hides_no_marker():
    import matplotlib.pyplot as plt

    from dpcopt.plotting.compare import plot_gaps

    s = Scenario(grid=GridMap.empty(4, 1), agents=(Agent("a", (0, 0), (3, 0)),), horizon=3)
    c = compare.compare_methods(s, ["independent", "milp"])
    ax = plot_gaps(c)
    try:
        assert ax.get_ylim()[0] == 0.0
        ax.figure.canvas.draw()
        legend = ax.get_legend().get_window_extent()
        inside = ax.get_window_extent()
        assert legend.x0 >= inside.x1  # outside the axes: nothing drawn in them is covered
    finally:
        plt.close(ax.figure)
