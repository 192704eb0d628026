"""Exceptions for bad input.

Every error a user can cause by what they wrote is an :class:`InputError`
(a :class:`ValueError`), carrying the file, the key and the offending value so
that the CLI prints exactly one line and exits with code 2.
"""

from __future__ import annotations

from typing import Any

__all__ = ["InputError", "ScenarioError", "PlanError", "OptionError"]

_MISSING = object()


class InputError(ValueError):
    """Bad input: names the file, the key and the value.

    Parameters
    ----------
    message : str
        What is wrong, in words.
    file : str, optional
        The file the value came from.
    key : str, optional
        The key (a dotted path such as ``constraints.separation``) or the option.
    value : object, optional
        The offending value; shown as ``(got ...)`` when given.

    Examples
    --------
    >>> str(InputError("must be positive", file="s.yaml", key="horizon", value=-1))
    's.yaml: horizon: must be positive (got -1)'
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        key: str | None = None,
        value: Any = _MISSING,
    ) -> None:
        self.reason = message
        self.file = file
        self.key = key
        self.value = value
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [p for p in (self.file, self.key) if p]
        head = ": ".join(parts)
        text = f"{head}: {self.reason}" if head else self.reason
        if self.value is not _MISSING:
            text += f" (got {self.value!r})"
        return " ".join(text.split())  # always one line

    def with_file(self, file: str) -> InputError:
        """The same error, attributed to ``file`` when it names none yet.

        Parameters
        ----------
        file : str
            The file to name.

        Returns
        -------
        InputError
            This error (its message now starts with the file).

        Examples
        --------
        >>> str(InputError("expected a number", key="horizon").with_file("s.yaml"))
        's.yaml: horizon: expected a number'
        """
        if self.file is None:
            self.file = file
            self.args = (self._format(),)
        return self

    def __str__(self) -> str:
        return self._format()


class ScenarioError(InputError):
    """A scenario file (or the map or scen it names) is malformed.

    Examples
    --------
    >>> isinstance(ScenarioError("missing key", key="map"), InputError)
    True
    """


class PlanError(InputError):
    """A plan file is malformed.

    Examples
    --------
    >>> str(PlanError("expected [x, y]", file="plan.json", key="paths.a[3]", value=1.5))
    'plan.json: paths.a[3]: expected [x, y] (got 1.5)'
    """


class OptionError(InputError, TypeError):
    """An unknown method or option, or an option of the wrong type.

    Examples
    --------
    >>> isinstance(OptionError("unknown option", key="sed", value=1), TypeError)
    True
    """
