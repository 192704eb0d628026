"""DPC's option values checked without a scenario (:func:`dpcopt.solve.check_options`).

The same checks :func:`dpcopt.dpc.solve_dpc` makes before it reads the
scenario, from the same validators (:class:`~dpcopt.dpc.options.Settings`,
:func:`~dpcopt.dpc.options.check_count`,
:func:`~dpcopt.dpc.protocol.run.check_execution`), so that a benchmark suite
rejects a bad value when it loads instead of running it into error rows.
What needs the scenario (a ``horizon`` other than the scenario's own) is
still checked when the method runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from dpcopt.dpc.options import Settings, check_count
from dpcopt.dpc.protocol.run import NETWORK_DEFAULTS, check_execution
from dpcopt.errors import OptionError

__all__ = ["check_dpc_options"]


def check_dpc_options(options: Mapping[str, Any]) -> None:
    """Raise for a value :func:`~dpcopt.dpc.solve_dpc` would reject before planning.

    Parameters
    ----------
    options : mapping
        Every keyword option of :func:`~dpcopt.dpc.solve_dpc` (defaults filled in).

    Raises
    ------
    OptionError
        The first bad value, naming its option and the value.

    Examples
    --------
    >>> from dpcopt.solve import method_options
    >>> check_dpc_options(method_options("dpc"))
    >>> check_dpc_options({**method_options("dpc"), "step": -1})
    Traceback (most recent call last):
    ...
    dpcopt.errors.OptionError: step: expected a finite number > 0 (got -1)
    """
    Settings(**{k: options[k] for k in Settings.__dataclass_fields__ if k in options})
    check_count(options["max_extensions"], "max_extensions", minimum=0)
    check_execution(options["execution"], **{k: options[k] for k in NETWORK_DEFAULTS})
    if options["horizon"] is not None:
        check_count(options["horizon"], "horizon", minimum=0)
    if options["start_horizon"] is not None:
        check_count(options["start_horizon"], "start_horizon", minimum=0)
        if options["horizon"] is not None:
            raise OptionError(
                "the horizon is fixed (by the scenario or the horizon option)",
                key="start_horizon",
                value=options["start_horizon"],
            )
