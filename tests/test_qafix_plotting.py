"""Regressions from review: ``SimulationResult.plot`` options, numpy arrays of Axes as ``ax``."""

from __future__ import annotations

import inspect

import matplotlib.pyplot as plt
import numpy as np
import pytest

from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
from dpcopt.control.result import SimulationResult
from dpcopt.formation import Topology, analyze
from dpcopt.plotting import plot_history, plot_simulation, plot_stability


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _run():
    names = ("lead", "f")
    return simulate(
        ControlConfig(
            names=names,
            position=np.array([[0.0, 0.0], [2.0, 0.0]]),
            desired=Desired(
                PiecewiseLinearReference.waypoints([[0.0, 0.0], [3.0, 0.0]], speed=1.0),
                np.array([[0.0, 0.0], [0.0, -2.0]]),
            ),
            topology=Topology(names, [[0, 0], [1, 0]]),
            duration=1.0,
        )
    )


def _keywords(f) -> dict[str, object]:
    params = inspect.signature(f).parameters.values()
    return {p.name: p.default for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY}


def test_simulation_result_plot_takes_what_plot_simulation_takes():
    assert _keywords(SimulationResult.plot) == _keywords(plot_simulation)
    assert not any(
        p.kind is inspect.Parameter.VAR_KEYWORD
        for p in inspect.signature(SimulationResult.plot).parameters.values()
    )
    run = _run()
    fig = plt.figure()
    axes = [fig.add_subplot(2, 2, 1), fig.add_subplot(2, 2, 2, projection="3d")]
    axes += [fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)]
    p = run.plot(ax=axes)
    assert p.figure is fig and list(p) == axes
    with pytest.raises(TypeError, match="colour"):
        run.plot(colour="r")  # type: ignore[call-arg]


def test_a_numpy_array_of_axes_is_accepted():
    cycle = Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1))
    fig, axes = plt.subplots(1, 2)
    p = plot_stability(analyze(cycle), ax=axes)
    assert p.figure is fig and list(p) == list(axes)
    assert p["gain"].get_lines()  # drawn into the caller's axes

    h = [
        {"iteration": 0, "phase": "consensus", "horizon": 5, "cost": 3.0, "violation": 1.0,
         "violated_pairs": 1, "max_weight": 0.0},
        {"iteration": 1, "phase": "improve", "horizon": 6, "cost": 2.0, "violation": 0.0,
         "violated_pairs": 0, "max_weight": 1.0},
    ]  # fmt: skip
    fig, grid = plt.subplots(3, 1)
    p = plot_history(h, ax=grid)
    assert list(p) == list(grid.flat)
    assert p["violation"].get_lines()[0].get_ydata().tolist() == [1.0, 0.0]
    fig, wrong = plt.subplots(2, 2)
    with pytest.raises(ValueError, match="got 4"):
        plot_history(h, ax=wrong)


def test_plot_simulation_into_a_subplots_grid():
    run = _run()
    fig, grid = plt.subplots(2, 2)
    grid[0, 1].remove()
    grid[0, 1] = fig.add_subplot(2, 2, 2, projection="3d")
    p = plot_simulation(run, ax=grid)
    assert p.names == ("trajectories", "space_time", "error_x", "error_y")
    assert p["space_time"] is grid[0, 1] and p["error_y"] is grid[1, 1]
