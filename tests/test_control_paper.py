"""The paper's section 5 scenarios: Table 1 tracking errors and Table 2 separations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dpcopt.control import config_from_scenario, run_metrics, simulate
from dpcopt.loading import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenarios"
SCENARIOS = ["paper-circle.yaml", "paper-circle-obstacles.yaml"]
TABLE1_T0 = {"leader": [21, 7], "f1": [20, 28], "f2": [-19, 27.7], "f3": [-20, 15]}


def _check(metrics: dict) -> None:
    r = metrics["separation"]
    for name, rows in metrics["tracking_error"].items():
        assert rows[0][0] == 0.0 and rows[0][1:] == pytest.approx(TABLE1_T0[name])
        t50 = [row for row in rows if row[0] == 50.0][0]
        assert np.abs(t50[1:]).max() <= 0.5  # the goal; the paper's range is |e| <= 3.5 m
    assert metrics["min_distance"] > r and metrics["breaches"] == 0
    assert metrics["obstacle_entries"] == 0 and metrics["obstacle_breaches"] == 0
    assert metrics["guard_failures"] == 0


@pytest.mark.parametrize("name", SCENARIOS)
def test_first_minute(name: str) -> None:
    cfg = config_from_scenario(load_scenario(EXAMPLES / name))
    cfg = dataclasses.replace(cfg, duration=60.0, settle_time=None)
    _check(run_metrics(simulate(cfg)))


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_whole_run(name: str) -> None:
    metrics = run_metrics(simulate(config_from_scenario(load_scenario(EXAMPLES / name))))
    _check(metrics)
    assert metrics["min_distance_settled"] > metrics["separation"]
    if "obstacles" in name:
        assert metrics["obstacles"] == 4 and metrics["min_obstacle_clearance"] > 0.5
