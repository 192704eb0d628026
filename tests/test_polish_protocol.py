"""The distributed DPC history carries every key of ``HISTORY_KEYS`` with the centralised meaning."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

import dpcopt
from dpcopt.dpc import HISTORY_KEYS
from dpcopt.loading import load_scenario


@pytest.mark.parametrize(
    "options",
    [
        {"loss": 0.3, "delay": "uniform:0-3", "seed": 5, "max_rounds": 400},
        {"loss": 0.0, "seed": 1},
        {"loss": 1.0, "max_rounds": 20},  # nobody ever hears anybody: many invalid rounds
    ],
)
def test_protocol_history_has_the_anytime_keys(options):
    s = load_scenario(EXAMPLES / "crossing-8x8.yaml")
    r = dpcopt.solve(s, method="dpc", execution="distributed", **options)
    history = r.extra["history"]
    assert history and all(set(HISTORY_KEYS) <= set(h) for h in history)
    best, cpu = None, 0.0
    for h in history:
        assert h["valid"] is (h["violation"] == 0.0)
        if h["valid"] and (best is None or h["cost"] < best):
            best = h["cost"]
        assert h["best_cost"] == best  # the cheapest valid plan so far, never increasing
        assert h["cpu_time"] >= cpu >= 0.0
        cpu = h["cpu_time"]
    if r.extra["agreed"]:
        assert history[-1]["valid"] and history[-1]["best_cost"] <= r.cost + 1e-9
