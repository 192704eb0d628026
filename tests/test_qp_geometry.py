"""Polygons around and inside discs, free boxes, and the OSQP glue of the continuous formulation."""

from __future__ import annotations

import math

import numpy as np
import osqp
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from dpcopt.scenario import GridMap
from formulations.free_regions import free_box, segment_regions, waypoint_regions
from formulations.polygons import inner_polygon, outer_polygon
from formulations.qp_problem import (
    OSQP_STATUS,
    Objective,
    Pattern,
    certifies_infeasibility,
    dual_bound,
    objective_value,
    osqp_status,
    quadratic_objective,
)

angles = st.floats(-math.pi, math.pi, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.1, 10), st.integers(3, 24), angles, angles, st.floats(0, 1))
def test_outer_polygon_contains_the_disc(radius, sides, rotation, theta, frac):
    p = radius * frac * np.array([[math.cos(theta), math.sin(theta)]])
    assert outer_polygon(radius, sides, angle=rotation).contains(p, tolerance=1e-12)[0]


@settings(max_examples=60, deadline=None)
@given(st.floats(0.1, 10), st.integers(3, 24), angles)
def test_inner_polygon_lies_inside_the_disc_with_its_vertex_on_the_circle(radius, sides, vertex):
    poly = inner_polygon(radius, sides, vertex_angle=vertex)
    # The polygon is the convex hull of its vertices: all on the circle, all inside.
    vertices = radius * np.stack(
        [
            np.cos(vertex + 2 * np.pi * np.arange(sides) / sides),
            np.sin(vertex + 2 * np.pi * np.arange(sides) / sides),
        ],
        axis=1,
    )
    assert poly.contains(vertices, tolerance=1e-9).all()
    beyond = 1.001 * vertices
    assert not poly.contains(beyond).any()


def test_polygon_arguments_are_checked():
    with pytest.raises(ValueError, match="sides >= 3"):
        outer_polygon(1.0, 2)
    with pytest.raises(ValueError, match="radius"):
        inner_polygon(-1.0, 8)


@st.composite
def maps_and_cells(draw):
    w, h = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    free = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    cells = [(x, y) for y in range(h) for x in range(w) if free[y, x]]
    if not cells:
        free[0, 0] = True
        cells = [(0, 0)]
    return GridMap(free), draw(st.sampled_from(cells)), draw(st.integers(0, 3))


@settings(max_examples=80, deadline=None)
@given(maps_and_cells())
def test_free_box_is_free_contains_its_cell_and_cannot_grow(case):
    grid, cell, radius = case
    b = free_box(grid, [cell], radius=radius)
    assert b.x0 <= cell[0] <= b.x1 and b.y0 <= cell[1] <= b.y1
    assert grid.free[b.y0 : b.y1 + 1, b.x0 : b.x1 + 1].all()
    assert cell[0] - b.x0 <= radius and b.x1 - cell[0] <= radius
    # Maximal: no side can take one more row/column (within the radius) that is free.
    w, h = grid.width, grid.height
    growths = [
        (b.x0 - 1 >= max(0, cell[0] - radius), (slice(b.y0, b.y1 + 1), b.x0 - 1)),
        (b.x1 + 1 <= min(w - 1, cell[0] + radius), (slice(b.y0, b.y1 + 1), b.x1 + 1)),
        (b.y0 - 1 >= max(0, cell[1] - radius), (b.y0 - 1, slice(b.x0, b.x1 + 1))),
        (b.y1 + 1 <= min(h - 1, cell[1] + radius), (b.y1 + 1, slice(b.x0, b.x1 + 1))),
    ]
    for allowed, strip in growths:
        if allowed:
            assert not grid.free[strip].all()


def test_free_box_refuses_a_corner_cut():
    with pytest.raises(ValueError, match="not free"):
        free_box(GridMap.from_rows(["..", ".@"]), [(0, 1), (1, 0)])


def test_segment_regions_hold_both_ends_of_each_step():
    grid = GridMap.from_rows(["....", ".@..", "...."])
    path = np.array([[0, 0], [1, 0], [2, 0], [3, 1], [3, 2], [3, 2]])
    regions = segment_regions(grid, path, radius=2, clearance=0.05)
    for t in range(len(path) - 1):
        lo, hi = regions[t]
        assert np.all(lo <= path[t]) and np.all(path[t] <= hi)
        assert np.all(lo <= path[t + 1]) and np.all(path[t + 1] <= hi)
    points = waypoint_regions(regions)
    assert np.all(points[:, 0] <= path) and np.all(path <= points[:, 1])


# -- OSQP glue -------------------------------------------------------------


def test_every_osqp_status_is_mapped_to_a_contract_word():
    assert set(OSQP_STATUS) == set(osqp.SolverStatus)
    assert {w for w, _ in OSQP_STATUS.values()} <= {"optimal", "feasible", "infeasible", "unknown"}
    assert osqp_status(int(osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE))[0] == "infeasible"
    assert osqp_status(999)[0] == "unknown"


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_pattern_values_follow_insertion_order(seed):
    rng = np.random.default_rng(seed)
    n = 6
    pattern = Pattern(n)
    dense = []
    entries = []
    for _ in range(rng.integers(1, 5)):
        rows = rng.integers(1, 4)
        width = rng.integers(1, n + 1)
        cols = np.stack([rng.permutation(n)[:width] for _ in range(rows)])
        pattern.add(cols)
        vals = rng.normal(size=cols.shape)
        for c, v in zip(cols, vals, strict=True):
            row = np.zeros(n)
            row[c] = v
            dense.append(row)
        entries.append(vals.ravel())
    A = pattern.matrix()
    A.data = pattern.values(np.concatenate(entries))
    np.testing.assert_allclose(A.toarray(), np.array(dense))


def test_quadratic_objective_matches_direct_evaluation():
    rng = np.random.default_rng(3)
    starts, goals = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
    obj = quadratic_objective(starts, goals, horizon=5, length_weight=1.3, smooth_weight=0.7)
    x = rng.normal(size=2 * 4 * 2)
    traj = np.concatenate([starts[:, None], x.reshape(2, 4, 2), goals[:, None]], axis=1)
    assert obj.value(x) == pytest.approx(objective_value(traj, 1.3, 0.7))


def test_dual_bound_of_a_one_dimensional_qp():
    # min x^2 s.t. x >= 1: optimum 1, multiplier y = -2 on the lower side.
    obj = Objective(sp.csc_matrix([[2.0]]), np.zeros(1), 0.0)
    A = sp.csc_matrix([[1.0]])
    l, u = np.array([1.0]), np.array([np.inf])
    assert dual_bound(obj, A, l, u, np.array([-2.0])) == pytest.approx(1.0)
    assert dual_bound(obj, A, l, u, np.array([-1.0])) == pytest.approx(0.75)  # any y: below 1
    assert dual_bound(obj, A, l, u, np.array([5.0])) == pytest.approx(0.0)  # infinite side dropped


def test_infeasibility_certificate_check():
    # x >= 1 and x <= 0 with |x| <= 2.
    A = sp.csc_matrix([[1.0], [1.0]])
    l, u = np.array([1.0, -np.inf]), np.array([np.inf, 0.0])
    radius = np.array([2.0])
    assert certifies_infeasibility(A, l, u, np.array([-1.0, 1.0]), radius)
    assert not certifies_infeasibility(A, l, u, np.array([1.0, 1.0]), radius)
    assert not certifies_infeasibility(A, l, u, np.zeros(2), radius)
    # 0 <= x <= 1 is feasible: no y may certify it.
    u2 = np.array([np.inf, 1.0])
    l2 = np.array([0.0, -np.inf])
    for y in ([-1.0, 1.0], [1.0, -1.0], [-1.0, 0.5]):
        assert not certifies_infeasibility(A, l2, u2, np.array(y), radius)
