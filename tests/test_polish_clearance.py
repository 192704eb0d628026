"""``RefineSettings.clearance`` and ``segment_regions`` accept the same range (one bound)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dpcopt.scenario import GridMap
from formulations.free_regions import CLEARANCE_RANGE, segment_regions
from formulations.qp_refine import RefineSettings

GRID = GridMap.from_rows(["...", ".@."])
PATH = [(0, 1), (0, 0), (1, 0)]


def _accepts(call) -> bool:
    try:
        call()
    except ValueError as exc:
        assert str(exc).startswith("clearance: expected a number in (0, 0.5)")
        return False
    return True


EDGES = [
    0.0,
    0.5,
    -0.0,
    1e-12,
    0.5 - 1e-12,
    -1e-12,
    0.5 + 1e-12,
    1,
    True,
    float("nan"),
    float("inf"),
]


@given(st.one_of(st.sampled_from(EDGES), st.floats(-1.0, 1.5)))
def test_both_accept_the_same_clearances(c):
    settings = _accepts(lambda: RefineSettings(clearance=c))
    regions = _accepts(lambda: segment_regions(GRID, PATH, radius=1, clearance=c))
    assert settings == regions
    low, high = CLEARANCE_RANGE
    assert settings == (not isinstance(c, bool) and low < c < high)


@pytest.mark.parametrize("c", [0.0, 0.5])
def test_the_open_ends_are_refused_by_both(c):
    with pytest.raises(ValueError, match="clearance"):
        RefineSettings(clearance=c)
    with pytest.raises(ValueError, match="clearance"):
        segment_regions(GRID, PATH, clearance=c)
