"""``GridGraph.nodes`` names a cell off the map instead of wrapping around or raising IndexError."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from dpcopt.graph import grid_graph
from dpcopt.scenario import GridMap

GRID = grid_graph(GridMap.from_rows(["..@.", "....", ".@.."]), moves=4)  # 4 wide, 3 high


@given(st.integers(-6, 9), st.integers(-6, 9))
def test_nodes_agree_with_node_on_the_map_and_refuse_off_it(x, y):
    on = 0 <= x < GRID.width and 0 <= y < GRID.height
    if on:
        got = int(GRID.nodes([[x, y]])[0])
        assert got == int(GRID.index[y, x])
        if got >= 0:
            assert got == GRID.node((x, y))
    else:
        with pytest.raises(ValueError, match=rf"cell \[{x}, {y}\] is off the 4x3 map"):
            GRID.nodes(np.array([[[0, 0], [x, y]]]))  # any leading shape


@given(st.integers(-3, 3))
def test_a_negative_coordinate_does_not_wrap(dx):
    assume(dx < 0)
    with pytest.raises(ValueError, match="off the 4x3 map"):
        GRID.nodes([[GRID.width + dx, 0], [dx, 0]])  # (dx, 0) would read the far column


def test_nodes_keep_blocked_cells_as_minus_one_and_check_the_shape():
    assert GRID.nodes([[2, 0], [1, 2], [3, 2]]).tolist() == [-1, -1, int(GRID.index[2, 3])]
    assert GRID.nodes(np.zeros((0, 2), dtype=int)).shape == (0,)
    with pytest.raises(ValueError, match="last axis"):
        GRID.nodes([[0, 0, 0]])
