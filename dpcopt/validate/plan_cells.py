"""Turn whatever a caller or a plan file calls "paths" into per-agent cell arrays.

(Named ``plan_cells`` so as not to clash with :mod:`dpcopt.paths`, the DP kernel.)

Defensive by design: the validator is handed plans from every planner and from
users' files, so a malformed path becomes a :class:`Violation`, never a crash.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dpcopt.scenario import Scenario
from dpcopt.validate.violations import Violation

__all__ = ["parse_paths"]

# Integral floats beyond this lose exactness; no grid is that large anyway.
_MAX_COORD = 2.0**52


def parse_paths(scenario: Scenario, paths: Any) -> tuple[list[np.ndarray | None], list[Violation]]:
    """Per scenario agent, its ``(n, 2)`` int64 cells (None if missing or unusable).

    ``paths`` is a mapping ``name -> cells`` or a sequence / array of paths in
    agent order. Violations: ``missing_agent``, ``unknown_agent`` and
    ``malformed`` (a path that is not a list of cells, or a cell that is not
    two integers: NaN, infinite, fractional, text, a boolean, a scalar, three
    numbers). ``off_map`` is left to the rules: it means a cell outside the map.

    Parameters
    ----------
    scenario : Scenario
        Supplies the agents' names and order.
    paths : mapping or array_like
        ``name -> sequence of [x, y]`` (keys compared as ``str``), or a
        sequence / array of paths in agent order (extra entries are
        ``unknown_agent`` violations). Anything else is reported, not raised.

    Returns
    -------
    cells : list of (n, 2) int64 array or None
        One entry per scenario agent, in scenario order.
    violations : list of Violation
        What was wrong with the input itself.

    Examples
    --------
    >>> from dpcopt.scenario import Agent, GridMap, Scenario
    >>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
    >>> cells, found = parse_paths(s, {"a": [[0, 0], [1, 0]], "zed": []})
    >>> cells[0].tolist(), [str(v) for v in found]
    ([[0, 0], [1, 0]], ['unknown_agent: zed: not an agent of the scenario'])
    """
    names = scenario.agent_names
    found: list[Violation] = []
    if isinstance(paths, Mapping):
        given = list(paths.items())
        by_name = {str(k): v for k, v in given}
        raw: list[Any] = [by_name.get(n, _MISSING) for n in names]
        for key, _ in given:
            if str(key) not in names:
                found.append(
                    Violation("unknown_agent", (str(key),), detail="not an agent of the scenario")
                )
    elif (
        isinstance(paths, np.ndarray)
        and paths.ndim >= 1
        or (isinstance(paths, Sequence) and not isinstance(paths, (str, bytes)))
    ):
        raw = [paths[k] if k < len(paths) else _MISSING for k in range(len(names))]
        for k in range(len(names), len(paths)):
            found.append(
                Violation(
                    "unknown_agent", (f"#{k}",), detail=f"path {k} but only {len(names)} agents"
                )
            )
    else:
        raise TypeError(
            "paths: expected a mapping name -> list of [x, y] cells or a (K, T+1, 2) array,"
            f" got {type(paths).__name__}"
        )
    cells: list[np.ndarray | None] = []
    for name, path in zip(names, raw, strict=True):
        if path is _MISSING:
            found.append(Violation("missing_agent", (name,), detail="no path for this agent"))
            cells.append(None)
            continue
        arr, bad = _as_cells(path, name)
        cells.append(arr)
        found.extend(bad)
    return cells, found


class _Missing:
    def __repr__(self) -> str:  # pragma: no cover - debugging aid
        return "<missing>"


_MISSING = _Missing()


def _as_cells(path: Any, name: str) -> tuple[np.ndarray | None, list[Violation]]:
    if isinstance(path, (str, bytes, Mapping)) or not _iterable(path):
        detail = f"expected a list of [x, y] cells, got {_show(path)}"
        return None, [Violation("malformed", (name,), detail=detail)]
    fast = None if _has_bools(path) else _fast_array(path)
    if fast is not None:
        return fast, []
    # Slow path, only for malformed input: find the offending cells one by one.
    bad: list[Violation] = []
    good: list[tuple[int, int]] = []
    for t, cell in enumerate(path):
        c = _cell(cell)
        if c is None:
            detail = f"cell {_show(cell)} is not [x, y] of two integers"
            bad.append(Violation("malformed", (name,), t, detail=detail))
        else:
            good.append(c)
    if bad:
        return None, bad
    return np.array(good, dtype=np.int64).reshape(-1, 2), []


def _has_bools(path: Any) -> bool:
    """JSON ``true`` is not a coordinate, though numpy would read it as 1."""
    if isinstance(path, np.ndarray):
        return path.dtype.kind == "b"
    return any(
        isinstance(v, (bool, np.bool_))
        for cell in path
        if isinstance(cell, (list, tuple))
        for v in cell
    )


def _iterable(x: Any) -> bool:
    try:
        iter(x)
    except TypeError:
        return False
    return True


def _fast_array(path: Any) -> np.ndarray | None:
    """The cells as int64 when ``path`` is a clean numeric (n, 2) array-like."""
    try:
        a = np.asarray(path)
    except (ValueError, TypeError):  # ragged or otherwise not an array
        return None
    if a.ndim == 1 and a.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if a.ndim != 2 or a.shape[1] != 2:
        return None
    if a.dtype.kind in "iu":
        return a.astype(np.int64)
    if a.dtype.kind == "f" and np.all(np.isfinite(a)):
        if np.all(np.abs(a) <= _MAX_COORD) and np.all(a == np.round(a)):
            return a.astype(np.int64)
    return None


def _cell(cell: Any) -> tuple[int, int] | None:
    if not isinstance(cell, (list, tuple, np.ndarray)) or len(cell) != 2:
        return None
    out = []
    for v in cell:
        if isinstance(v, (bool, np.bool_)):
            return None
        if isinstance(v, (int, np.integer)):
            if abs(int(v)) > _MAX_COORD:
                return None
            out.append(int(v))
        elif (
            isinstance(v, (float, np.floating))
            and math.isfinite(v)
            and abs(v) <= _MAX_COORD
            and v == round(v)
        ):
            out.append(int(v))
        else:
            return None
    return out[0], out[1]


def _show(value: Any) -> str:
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= 40 else text[:37] + "..."
