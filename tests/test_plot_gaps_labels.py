"""``plot_gaps``: bars from 0, and each method's gap to the best bound readable above its bar."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from dpcopt.compare import Comparison, ComparisonRow, compare_methods
from dpcopt.plotting.compare import gap_text, plot_gaps
from dpcopt.scenario import Agent, GridMap, Scenario


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _labels(ax):
    return [t for t in ax.texts if t.get_text()]


def test_small_gaps_are_labelled_in_percent_over_the_best_bound_line():
    rows = (
        ComparisonRow("milp", "feasible", 1118.0, 1116.0, 0.0018, 0.0018, 15.0, 67),
        ComparisonRow("dpc", "feasible", 1116.05, None, None, 0.00004, 2.0, 67),
        ComparisonRow("lp", "unknown", None, 1116.0, None, None, 15.0, 67),
    )
    c = Comparison("r32", 67, rows, best_bound=1116.0, best_bound_method="lp")
    ax = plot_gaps(c)
    assert ax.get_ylim()[0] == 0.0  # honest bars
    texts = _labels(ax)
    assert [t.get_text() for t in texts] == [
        "feasible\ngap 0.18%",
        "feasible\ngap 0.004%",  # would read as 0.0% with one fixed decimal
        "unknown",
    ]
    line = next(li for li in ax.lines if li.get_label() == "best proved bound")
    fig = ax.figure
    fig.canvas.draw()
    box = ax.get_window_extent()
    for t in texts:
        assert t.get_zorder() > line.get_zorder()
        assert t.get_bbox_patch() is not None and t.get_bbox_patch().get_facecolor()[3] == 1.0
        extent = t.get_window_extent()
        assert box.y0 <= extent.y0 and extent.y1 <= box.y1  # inside the axes, not clipped
        assert t.get_fontsize() >= 9


def test_gap_text_never_shows_a_positive_gap_as_zero():
    for g in (1e-7, 4e-5, 1e-4, 0.0018, 0.009, 0.0123, 0.5):
        text = gap_text(g)
        assert text.endswith("%") and float(text[:-1]) > 0
        assert float(text[:-1]) == pytest.approx(100 * g, rel=0.5)
    assert gap_text(0.0) == "0%"


def test_a_real_comparison_labels_the_gap_of_each_planning_method():
    s = Scenario(
        grid=GridMap.from_rows(["@.@", "..."]),
        agents=(Agent("a", (1, 1), (1, 1)), Agent("b", (0, 1), (2, 1))),
        moves=4,
        cost="time",
        horizon=4,
        separation=1.0,
        separation_check="steps",
        name="pocket",
    )
    c = compare_methods(s, ["independent", "milp"])
    texts = [t.get_text() for t in _labels(plot_gaps(c))]
    for r, text in zip(c.rows, texts):
        expected = (
            r.status if r.gap_to_best is None else f"{r.status}\ngap {gap_text(r.gap_to_best)}"
        )
        assert text == expected
    assert any("gap" in t for t in texts)
