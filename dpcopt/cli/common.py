"""What every command shares: the exit codes of SCENARIO.md (figures: :mod:`dpcopt.cli.figures`)."""

from __future__ import annotations

from typing import Any

__all__ = ["EXIT_PLAN", "EXIT_NO_PLAN", "EXIT_BAD_INPUT", "exit_code"]

EXIT_PLAN = 0
"""A valid plan was returned."""
EXIT_NO_PLAN = 1
"""No valid plan: infeasible or unknown."""
EXIT_BAD_INPUT = 2
"""Bad input: one line on stderr naming file, key and value."""


def exit_code(result: Any) -> int:
    """0 for a valid plan (``optimal`` or ``feasible``), 1 otherwise (SCENARIO.md).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> exit_code(SimpleNamespace(status="feasible")), exit_code(SimpleNamespace(status="unknown"))
    (0, 1)
    """
    return EXIT_PLAN if result.status in ("optimal", "feasible") else EXIT_NO_PLAN
