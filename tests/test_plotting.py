"""The plotting convention: plot_x(obj, *, ax=None) -> Axes or Panels, figures through pyplot."""

from __future__ import annotations

import ast
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

import dpcopt
from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
from dpcopt.formation import Topology, analyze
from dpcopt.plotting import (
    Panels,
    agent_colors,
    plot_history,
    plot_plan,
    plot_scenario,
    plot_simulation,
    plot_stability,
    plot_tracking_error,
    save_figure,
)
from dpcopt.scenario import Agent, CommunicationWindow, GridMap, Scenario

REPO = Path(__file__).resolve().parents[1]
SCENARIO = Scenario(
    grid=GridMap.from_rows(["....", ".@..", "...."]),
    agents=(Agent("a", (0, 0), (3, 0)), Agent("b", (0, 2), (3, 2))),
    communication=(CommunicationWindow(0, None, ((0, 1),), 3.0),),
    name="tiny",
)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_without_ax_a_pyplot_figure_is_made_and_with_ax_it_is_used():
    before = set(plt.get_fignums())
    ax = plot_scenario(SCENARIO)
    assert set(plt.get_fignums()) - before == {ax.figure.number}
    fig, mine = plt.subplots()
    assert plot_scenario(SCENARIO, ax=mine) is mine
    assert plt.get_fignums().count(fig.number) == 1


def test_plot_plan_takes_a_result_a_mapping_or_an_array():
    r = dpcopt.solve(SCENARIO, method="independent")
    by_result = plot_plan(SCENARIO, r)
    by_mapping = plot_plan(SCENARIO, r.paths)
    by_array = plot_plan(SCENARIO, np.array([r.paths[n] for n in SCENARIO.agent_names]))
    lines = [
        [line.get_xydata().tolist() for line in ax.get_lines()]
        for ax in (by_result, by_mapping, by_array)
    ]
    assert lines[0] == lines[1] == lines[2] and len(lines[0]) >= 2
    assert by_result.get_title() == "tiny: 4x3 map, 2 agents"  # no "a 4x3 map"


def test_plot_plan_of_an_infeasible_result_says_so():
    class NoPlan:
        paths = None

    with pytest.raises(ValueError, match="no plan"):
        plot_plan(SCENARIO, NoPlan())


def test_ax_is_keyword_only():
    fig, ax = plt.subplots()
    with pytest.raises(TypeError):
        plot_scenario(SCENARIO, ax)  # type: ignore[misc]


def test_history_panels_and_wrong_number_of_axes():
    h = [
        {"iteration": 0, "phase": "consensus", "horizon": 5, "cost": 3.0, "violation": 1.0,
         "violated_pairs": 1, "max_weight": 0.0},
        {"iteration": 1, "phase": "improve", "horizon": 6, "cost": 2.0, "violation": 0.0,
         "violated_pairs": 0, "max_weight": 1.0},
    ]  # fmt: skip
    p = plot_history(h)
    assert isinstance(p, Panels) and p.names == ("cost", "violation", "max_weight")
    assert p["violation"].get_lines()[0].get_ydata().tolist() == [1.0, 0.0]
    fig, axes = plt.subplots(1, 2)
    with pytest.raises(ValueError, match="3 panels"):
        plot_history(h, ax=axes)
    with pytest.raises(ValueError, match="empty"):
        plot_history([])


def test_history_of_a_dpc_run_saves_as_png(tmp_path):
    r = dpcopt.solve(SCENARIO, method="dpc")
    out = save_figure(plot_history(r.extra["history"]), tmp_path / "h.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _run():
    names = ("lead", "f")
    cfg = ControlConfig(
        names=names,
        position=np.array([[0.0, 0.0], [2.0, 0.0]]),
        velocity=np.zeros((2, 2)),
        estimate=np.array([[0.0, 0.0], [2.0, 0.0]]),
        desired=Desired(
            PiecewiseLinearReference.waypoints([[0.0, 0.0], [3.0, 0.0]], speed=1.0),
            np.array([[0.0, 0.0], [0.0, -2.0]]),
        ),
        topology=Topology(names, [[0, 0], [1, 0]]),
        duration=2.0,
    )
    return simulate(cfg)


def test_simulation_result_plot_and_single_panels():
    run = _run()
    p = run.plot()
    assert p.names == ("trajectories", "space_time", "error_x", "error_y")
    assert p["space_time"].name == "3d"
    assert plot_simulation(run, ax=list(p)).figure is p.figure
    ax = plot_tracking_error(run, axis=1)
    assert len(ax.get_lines()) == 2 + 1  # two agents and the zero line
    with pytest.raises(ValueError, match="axis"):
        plot_tracking_error(run, axis=2)


def test_stability_report_plot_shows_both_loops():
    cycle = Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1))
    p = analyze(cycle, gamma=1.0, pinning=[1, 0, 0, 0]).plot()
    labels = [t.get_text() for t in p["gain"].get_legend().get_texts()]
    assert any("pinned (L + B)" in t for t in labels)
    assert any("0.5433" in t for t in labels) and any("0.7071" in t for t in labels)
    assert len(plot_stability([("x", analyze(cycle))])) == 2


def test_one_color_helper():
    assert len(agent_colors(25)) == 25 and len(set(agent_colors(10))) == 10


def test_no_module_selects_a_backend_and_plotting_imports_no_solver():
    for path in [*(REPO / "dpcopt").rglob("*.py"), *(REPO / "formulations").rglob("*.py")]:
        if path.parent.name == "cli":
            continue  # the CLI may, when it writes files
        assert "matplotlib.use(" not in path.read_text(), path
    for path in (REPO / "dpcopt" / "plotting").glob("*.py"):
        tree = ast.parse(path.read_text())
        names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        bad = {
            n
            for n in names
            if n and n.split(".")[:2] in (["dpcopt", "solve"], ["dpcopt", "result"])
        }
        assert not bad, (path, bad)


def test_animate_simulation_writes_one_frame_per_sample(tmp_path):
    from PIL import Image

    from dpcopt.plotting import animate_simulation

    run = _run()
    out = animate_simulation(run, tmp_path / "run.gif", frames=5)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 5
