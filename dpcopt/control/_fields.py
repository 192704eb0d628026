"""Typed reads from a raw mapping with errors that name file, key and value.

Internal to :mod:`dpcopt.control.parse`.

Examples
--------
>>> s = Section({"gamma": 2, "name": "x"}, "control", "s.yaml")
>>> s.number("gamma", 1.0, low=0.0), s.number("l0", 1.0, low=0.0)
(2.0, 1.0)
>>> s.number("name", 1.0)
Traceback (most recent call last):
...
dpcopt.errors.InputError: s.yaml: control.name: expected a finite number (got 'x')
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dpcopt.errors import InputError

__all__ = ["Section", "is_number"]


def is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


class Section:
    """A mapping found at ``key`` of ``file``, read one typed value at a time."""

    def __init__(self, data: Any, key: str, file: str | None) -> None:
        if not isinstance(data, Mapping):
            raise InputError("expected a mapping", file=file, key=key, value=data)
        self.data, self.key, self.file = data, key, file

    def path(self, name: str) -> str:
        if not name:
            return self.key
        return f"{self.key}.{name}" if self.key else name

    def error(self, message: str, name: str, value: Any = None) -> InputError:
        if value is None and name in self.data:
            value = self.data[name]
        return InputError(message, file=self.file, key=self.path(name), value=value)

    def reject_unknown(self, allowed: set[str] | frozenset[str]) -> None:
        for name in self.data:
            if name not in allowed:
                raise self.error(
                    f"unknown key (expected one of {', '.join(sorted(allowed))})", str(name), name
                )

    def has(self, name: str) -> bool:
        return name in self.data and self.data[name] is not None

    def sub(self, name: str) -> Section:
        return Section(self.data[name], self.path(name), self.file)

    def number(
        self,
        name: str,
        default: float | None,
        *,
        low: float | None = None,
        strict: bool = False,
        high: float | None = None,
    ) -> float | None:
        """A finite number in ``[low, high]`` (``(low, ...]`` when ``strict``)."""
        if not self.has(name):
            return default
        v = self.data[name]
        if not is_number(v) or not math.isfinite(v):
            raise self.error("expected a finite number", name)
        if low is not None and (v < low or (strict and v == low)):
            raise self.error(f"expected a number {'>' if strict else '>='} {low:g}", name)
        if high is not None and v > high:
            raise self.error(f"expected a number <= {high:g}", name)
        return float(v)

    def integer(self, name: str, default: int | None, *, low: int) -> int | None:
        if not self.has(name):
            return default
        v = self.data[name]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            raise self.error(f"expected an integer >= {low}", name)
        return int(v)

    def boolean(self, name: str, default: bool) -> bool:
        if not self.has(name):
            return default
        v = self.data[name]
        if not isinstance(v, bool):
            raise self.error("expected true or false", name)
        return v

    def choice(self, name: str, default: str, options: Sequence[str]) -> str:
        if not self.has(name):
            return default
        v = self.data[name]
        if v not in options:
            raise self.error(f"expected one of {', '.join(options)}", name)
        return str(v)

    def text(self, name: str, default: str | None) -> str | None:
        if not self.has(name):
            return default
        v = self.data[name]
        if not isinstance(v, str) or not v:
            raise self.error("expected a non-empty string", name)
        return v

    def vector(self, name: str, sizes: Sequence[int], value: Any = None) -> np.ndarray:
        """A list of ``n`` finite numbers, ``n`` in ``sizes``."""
        v = self.data[name] if value is None else value
        if (
            isinstance(v, (str, bytes, Mapping))
            or not isinstance(v, Sequence)
            or len(v) not in sizes
            or not all(is_number(x) and math.isfinite(x) for x in v)
        ):
            want = " or ".join(str(s) for s in sorted(set(sizes)))
            raise self.error(f"expected a list of {want} finite numbers", name, v)
        return np.array(v, dtype=float)

    def numbers(self, name: str, default: Sequence[float] | None, *, low: float = 0.0) -> Any:
        """A list of finite numbers ``>= low``."""
        if not self.has(name):
            return default
        v = self.data[name]
        if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, Sequence):
            raise self.error("expected a list of numbers", name)
        for x in v:
            if not is_number(x) or not math.isfinite(x) or x < low:
                raise self.error(f"expected finite numbers >= {low:g}", name, value=x)
        return [float(x) for x in v]

    def per_agent(self, name: str, names: Sequence[str], sizes: Sequence[int]) -> dict[str, Any]:
        """``{agent: vector}`` for a mapping from agent names to coordinate lists."""
        if not self.has(name):
            return {}
        sec = self.sub(name)
        out = {}
        for who, v in sec.data.items():
            if who not in names:
                raise sec.error(
                    f"unknown agent (expected one of {', '.join(names)})", str(who), who
                )
            out[who] = sec.vector(str(who), sizes, value=v)
        return out
