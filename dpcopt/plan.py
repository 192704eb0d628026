"""One plan value type: :class:`Plan`, every agent's cells at every step.

Plans arrive in many shapes: a :class:`~dpcopt.result.Result`, a
``(K, tau + 1, 2)`` array in agent order, a mapping ``name -> cells`` (the
``paths`` of the plan JSON). :meth:`Plan.from_any` turns any of them into a
:class:`Plan` checked against a scenario's agents, or raises an
:class:`~dpcopt.errors.InputError` naming the file, key and value. Whether the
plan obeys the scenario's rules is the validator's question
(:func:`dpcopt.validate.validate_plan`), not this module's: the validator keeps
its own parser on purpose, so that a bad plan is a violation there.

Examples
--------
>>> from dpcopt.scenario import Agent, GridMap, Scenario
>>> s = Scenario(grid=GridMap.empty(3, 1), agents=(Agent("a", (0, 0), (2, 0)),))
>>> p = Plan.from_any(s, {"a": [[0, 0], [1, 0], [2, 0]]})
>>> p.horizon, p.names, p["a"].tolist()[-1]
(2, ('a',), [2, 0])
>>> p.to_mapping()
{'a': [[0, 0], [1, 0], [2, 0]]}
>>> Plan.from_any(s, {"b": [[0, 0]]})
Traceback (most recent call last):
...
dpcopt.errors.PlanError: paths.b: agent not in the scenario (a) (got 'b')
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dpcopt.errors import InputError, PlanError
from dpcopt.scenario import Scenario

__all__ = ["Plan"]

_NONE = object()  # "no value to show" (None is a value a user can write)


@dataclass(frozen=True, eq=False)
class Plan(Mapping):
    """Cells ``(x, y)`` of every agent at steps ``0..tau``, read-only.

    A :class:`Plan` is also a read-only mapping ``name -> (tau + 1, 2)`` array,
    so it goes wherever a ``paths`` mapping goes.

    Attributes
    ----------
    array : (K, tau + 1, 2) int ndarray
        Read-only; agents in the order of ``names``.
    names : tuple of str
        The agents, in the scenario's order.
    horizon : int
        ``tau`` (a property: ``array.shape[1] - 1``).

    Raises
    ------
    ValueError
        When ``array`` is not of shape ``(K, tau + 1, 2)`` with ``tau >= 0``, or
        ``names`` are not ``K`` distinct names. (:meth:`from_any` checks user
        input and raises an :class:`~dpcopt.errors.InputError` instead.)

    Examples
    --------
    >>> p = Plan([[[0, 0], [1, 0], [1, 1]]], ("a",))
    >>> p, p.horizon, list(p), p["a"][-1].tolist()
    (Plan(1 agents, horizon 2), 2, ['a'], [1, 1])
    >>> p.array[0, 0, 0] = 5
    Traceback (most recent call last):
    ...
    ValueError: assignment destination is read-only
    >>> Plan([[0, 0]], ("a",))
    Traceback (most recent call last):
    ...
    ValueError: expected a (K, tau + 1, 2) array of cells, got shape (1, 2)
    """

    array: np.ndarray
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        arr = np.array(self.array, dtype=np.int64)  # a private copy
        names = tuple(str(n) for n in self.names)
        if arr.ndim != 3 or arr.shape[2] != 2 or arr.shape[1] < 1:
            raise ValueError(f"expected a (K, tau + 1, 2) array of cells, got shape {arr.shape}")
        if len(names) != arr.shape[0] or len(set(names)) != len(names):
            raise ValueError(f"expected {arr.shape[0]} distinct agent names, got {names}")
        arr.setflags(write=False)
        object.__setattr__(self, "array", arr)
        object.__setattr__(self, "names", names)

    @property
    def horizon(self) -> int:
        """``tau``: each path has ``tau + 1`` cells."""
        return self.array.shape[1] - 1

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.array[self.names.index(name)]
        except ValueError:
            raise KeyError(name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented
        return self.names == other.names and np.array_equal(self.array, other.array)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Plan({len(self.names)} agents, horizon {self.horizon})"

    def to_mapping(self) -> dict[str, list[list[int]]]:
        """``{name: [[x, y], ...]}`` in plain Python (the plan JSON's ``paths``).

        Returns
        -------
        dict of str to list of [int, int]
            A new dict, agents in the order of ``names``.

        Examples
        --------
        >>> Plan([[[0, 0], [1, 0]], [[2, 0], [2, 0]]], ("a", "b")).to_mapping()
        {'a': [[0, 0], [1, 0]], 'b': [[2, 0], [2, 0]]}
        """
        return {n: self.array[k].tolist() for k, n in enumerate(self.names)}

    def padded(self, horizon: int) -> Plan:
        """The same plan at a longer ``horizon``: every agent waits at its last cell.

        Parameters
        ----------
        horizon : int
            The new ``tau``, at least the plan's own (equal gives an equal plan).

        Returns
        -------
        Plan
            ``horizon + 1`` cells per agent.

        Raises
        ------
        ValueError
            When ``horizon`` is shorter than the plan's.

        Examples
        --------
        >>> Plan([[[0, 0], [1, 0]]], ("a",)).padded(3).array[0].tolist()
        [[0, 0], [1, 0], [1, 0], [1, 0]]
        """
        if horizon < self.horizon:
            raise ValueError(f"cannot shorten a plan of horizon {self.horizon} to {horizon}")
        pad = np.repeat(self.array[:, -1:], horizon - self.horizon, axis=1)
        return Plan(np.concatenate([self.array, pad], axis=1), self.names)

    @classmethod
    def from_any(
        cls,
        scenario: Scenario,
        obj: Any,
        *,
        key: str = "paths",
        file: str | None = None,
        error: type[InputError] = PlanError,
    ) -> Plan:
        """A :class:`Plan` for ``scenario``'s agents from a Result, Plan, array or mapping.

        Parameters
        ----------
        scenario : Scenario
        obj : Result, Plan, (K, tau + 1, 2) array-like, or mapping name -> cells
            Anything with a ``paths`` attribute (a :class:`~dpcopt.result.Result`)
            is read through it. Cells are integers (integral floats are accepted).
        key, file : str, optional
            Named in the error (e.g. ``key="warm_start"`` for a method option).
        error : InputError subclass
            Raised on bad input (:class:`~dpcopt.errors.PlanError` by default,
            :class:`~dpcopt.errors.OptionError` for a method option).

        Returns
        -------
        Plan
            Agents in ``scenario``'s order (a :class:`Plan` with those names is
            returned as it is).

        Raises
        ------
        InputError
            An agent missing or unknown, ragged or non-integer cells, paths of
            different lengths, or no plan at all (a Result without paths).

        Examples
        --------
        >>> from dpcopt.errors import OptionError
        >>> from dpcopt.scenario import Agent, GridMap, Scenario
        >>> s = Scenario(grid=GridMap.empty(2, 1), agents=(Agent("a", (0, 0), (1, 0)),))
        >>> Plan.from_any(s, [[[0, 0], [1.0, 0]]]).to_mapping()
        {'a': [[0, 0], [1, 0]]}
        >>> Plan.from_any(s, [[[0, 0.5]]], key="warm_start", error=OptionError)
        Traceback (most recent call last):
        ...
        dpcopt.errors.OptionError: warm_start: expected integer cells [x, y] (got [[[0, 0.5]]])
        """
        names = scenario.agent_names

        def fail(reason: str, where: str | None = None, value: Any = _NONE) -> InputError:
            if value is _NONE:
                return error(reason, file=file, key=where or key)
            return error(reason, file=file, key=where or key, value=_brief(value))

        if isinstance(obj, Plan):
            if obj.names != names:
                raise fail(f"expected agents {list(names)}", value=list(obj.names))
            return obj
        if hasattr(obj, "paths") and not isinstance(obj, (Mapping, np.ndarray)):
            status = getattr(obj, "status", None)
            obj = obj.paths
            if obj is None:
                why = f" (status {status!r})" if status is not None else ""
                raise fail(f"the result holds no plan{why}")
        if isinstance(obj, Mapping):
            for name in obj:
                if name not in names:
                    raise fail(
                        f"agent not in the scenario ({', '.join(names)})", f"{key}.{name}", name
                    )
            rows = []
            for name in names:
                if name not in obj:
                    raise fail("missing path for this agent", f"{key}.{name}")
                rows.append(_cells(obj[name], fail, f"{key}.{name}"))
            lengths = {len(r) for r in rows}
            if len(lengths) > 1:
                first = len(rows[0])
                for name, r in zip(names, rows):
                    if len(r) != first:
                        raise fail(
                            f"expected {first} cells like the other paths", f"{key}.{name}", len(r)
                        )
            return cls(np.stack(rows), names)
        if isinstance(obj, (str, bytes)) or obj is None:
            raise fail("expected a plan (a Result, an array or a mapping name -> cells)", value=obj)
        try:
            arr = np.asarray(obj, dtype=float)
        except (TypeError, ValueError):
            raise fail("expected integer cells [x, y], got ragged or non-numeric data") from None
        k = len(names)
        if arr.ndim != 3 or arr.shape[0] != k or arr.shape[2] != 2 or arr.shape[1] < 1:
            raise fail(f"expected paths of shape ({k}, tau + 1, 2)", value=list(arr.shape))
        if not np.all(np.isfinite(arr)) or not np.array_equal(arr, np.round(arr)):
            raise fail("expected integer cells [x, y]", value=obj)
        return cls(arr.astype(np.int64), names)


def _cells(cells: Any, fail, where: str) -> np.ndarray:
    if isinstance(cells, np.ndarray):
        cells = cells.tolist()
    ok = isinstance(cells, Sequence) and not isinstance(cells, (str, bytes)) and len(cells) > 0
    if ok:
        for c in cells:
            if (
                not isinstance(c, Sequence)
                or isinstance(c, (str, bytes))
                or len(c) != 2
                or not all(_integral(v) for v in c)
            ):
                ok = False
                break
    if not ok:
        raise fail("expected a non-empty list of [x, y] integer cells", where, cells)
    return np.array(cells, dtype=float).astype(np.int64)


def _integral(v: Any) -> bool:
    if isinstance(v, (bool, np.bool_)):
        return False
    if isinstance(v, (int, np.integer)):
        return True
    return isinstance(v, (float, np.floating)) and float(v).is_integer()


def _brief(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    text = repr(value)
    return value if len(text) <= 60 else text[:57] + "..."
