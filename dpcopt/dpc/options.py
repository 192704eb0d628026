"""DPC's options as one frozen, validated value (the defaults live in :func:`dpcopt.dpc.solve_dpc`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dpcopt.dpc.weights import INCREMENT_RULES, SCOPES
from dpcopt.errors import OptionError

__all__ = ["UPDATES", "STARTS", "IMPROVERS", "Settings", "check_count"]

UPDATES = ("sequential", "synchronous")
STARTS = ("both", "prioritized", "independent")
IMPROVERS = ("lns", "sweeps", "both")
"""``improve_by``: sweeps (:mod:`dpcopt.dpc.improve`), LNS (:mod:`dpcopt.dpc.lns`) or both."""


@dataclass(frozen=True)
class Settings:
    """The options of one DPC run, checked at construction (:class:`~dpcopt.errors.OptionError`).

    Field names are the keyword options of :func:`dpcopt.dpc.solve_dpc`, whose
    docstring gives their meaning and defaults (there are none here, but for
    the two options added last, so that older callers still construct it).
    The numbers are stored as ``float``, ``improve`` as ``bool``.

    Attributes
    ----------
    max_iterations : int
        Consensus iterations in all, ``>= 0``.
    update : {"sequential", "synchronous"}
        The update order (:data:`UPDATES`).
    increment : {"constant", "proportional", "multiplicative"}
        How a violated weight grows (:data:`dpcopt.dpc.weights.INCREMENT_RULES`).
    step : float
        The increment's size, finite and ``> 0``.
    scope : {"both", "pair", "step"}
        Where a violated pair's weights grow (:data:`dpcopt.dpc.weights.SCOPES`).
    avoid : float
        Price added to every weight in a best response, finite and ``>= 0``.
    jitter : float
        Total random tie-breaking price over a path, finite and ``>= 0``.
    inertia : float
        Probability that an agent keeps its path in a synchronous iteration
        or a distributed round, in ``[0, 1)``.
    improve : bool
        Run improvement sweeps on a valid plan (a ``numpy.bool_`` is accepted).
    max_improve_sweeps : int
        Most improvement sweeps, ``>= 0``.
    seed : int
        Seed of every random draw, ``>= 0``.
    patience : int
        Iterations without a new lowest violation before a stage stops, ``>= 1``.
    start : {"both", "prioritized", "independent"}
        The starting plans (:data:`STARTS`).
    repair_avoid : float
        ``avoid`` while a prioritized start is repaired, finite and ``>= 0``.
    improve_by : {"lns", "sweeps", "both"}
        How a valid plan is improved (:data:`IMPROVERS`).
    lns_patience : int
        Rounds in a row without a cheaper plan after which the
        large-neighbourhood search stops, ``>= 1``.

    Raises
    ------
    OptionError
        Naming the first bad field found (counts first, then choices, then
        numbers): out of range or of the wrong type (a bool is not a number).

    Examples
    --------
    >>> Settings(max_iterations=10, update="gauss", increment="constant", step=0.25,
    ...     scope="both", avoid=0.0, jitter=0.0, inertia=0.5, improve=True,
    ...     max_improve_sweeps=5, seed=0, patience=10, start="both", repair_avoid=10.0)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: update: expected one of sequential, synchronous (got 'gauss')
    """

    max_iterations: int
    update: str
    increment: str
    step: float
    scope: str
    avoid: float
    jitter: float
    inertia: float
    improve: bool
    max_improve_sweeps: int
    seed: int
    patience: int
    start: str
    repair_avoid: float
    improve_by: str = "lns"
    lns_patience: int = 200

    def __post_init__(self) -> None:
        check_count(self.max_iterations, "max_iterations", minimum=0)
        check_count(self.max_improve_sweeps, "max_improve_sweeps", minimum=0)
        check_count(self.seed, "seed", minimum=0)
        check_count(self.patience, "patience", minimum=1)
        check_count(self.lns_patience, "lns_patience", minimum=1)
        _check_choice(self.update, "update", UPDATES)
        _check_choice(self.increment, "increment", INCREMENT_RULES)
        _check_choice(self.scope, "scope", SCOPES)
        _check_choice(self.start, "start", STARTS)
        _check_choice(self.improve_by, "improve_by", IMPROVERS)
        for key, positive in (
            ("step", True),
            ("avoid", False),
            ("jitter", False),
            ("inertia", False),
            ("repair_avoid", False),
        ):
            value = getattr(self, key)
            _check_number(value, key, positive=positive)
            object.__setattr__(self, key, float(value))
        if self.inertia >= 1:
            raise OptionError("expected a probability in [0, 1)", key="inertia", value=self.inertia)
        if not isinstance(self.improve, (bool, np.bool_)):
            raise OptionError("expected true or false", key="improve", value=self.improve)
        object.__setattr__(self, "improve", bool(self.improve))


def check_count(value: Any, key: str, *, minimum: int) -> None:
    """An integer (not a bool) ``>= minimum``, else an :class:`OptionError` naming ``key``.

    Parameters
    ----------
    value : object
        The option's value; a Python or NumPy integer passes.
    key : str
        The option's name, for the error.
    minimum : int
        The smallest value accepted.

    Raises
    ------
    OptionError
        When ``value`` is a bool, not an integer, or below ``minimum``.

    Examples
    --------
    >>> check_count(3, "seed", minimum=0)
    >>> check_count(True, "seed", minimum=0)
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: seed: expected an integer >= 0 (got True)
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise OptionError(f"expected an integer >= {minimum}", key=key, value=value)


def _check_choice(value: Any, key: str, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in choices:
        raise OptionError(f"expected one of {', '.join(choices)}", key=key, value=value)


def _check_number(value: Any, key: str, *, positive: bool) -> None:
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))
    ok = ok and math.isfinite(value) and (value > 0 if positive else value >= 0)
    if not ok:
        bound = "> 0" if positive else ">= 0"
        raise OptionError(f"expected a finite number {bound}", key=key, value=value)
