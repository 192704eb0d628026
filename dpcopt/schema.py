"""Declarative schemas for sections of a scenario file: keys, types, bounds, defaults, docs.

A :class:`Section` is a table of :class:`Key` entries (name, type, default,
doc); reading a raw mapping through it checks every key once, fills in the
defaults (constants, or values derived from keys read before) and checks the
section's :class:`Rule` s (relations between keys). The same table renders
the documentation (:func:`markdown_rows`) and checks values built in code
(:func:`check_code`), so a bound or a default is written down once.

Model layer: depends on nothing in dpcopt but :mod:`dpcopt.errors`.

Errors: reading a file raises :class:`~dpcopt.errors.ScenarioError` naming
the file, the key path and the value; checking code values raises
``TypeError`` / ``ValueError`` naming the attribute.

Examples
--------
>>> s = Section((Key("gain", Number(low=0, above=True), "a gain", default=1.0),))
>>> dict(s.read({"gain": 2}, "ctl", Context(file="s.yaml")))
{'gain': 2.0}
>>> s.read({"gain": 0}, "ctl", Context(file="s.yaml"))
Traceback (most recent call last):
...
dpcopt.errors.ScenarioError: s.yaml: ctl.gain: expected a number > 0 (got 0)
>>> check_code(s, {"gain": "x"})
Traceback (most recent call last):
...
TypeError: gain: expected a finite number (got 'x')
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from dpcopt.errors import ScenarioError

__all__ = [
    "Context",
    "Values",
    "Key",
    "Rule",
    "Number",
    "Integer",
    "Flag",
    "Choice",
    "Text",
    "Agent",
    "Vector",
    "PerAgent",
    "ListOf",
    "Section",
    "Forms",
    "check_code",
    "markdown_rows",
    "is_number",
    "is_list",
    "join",
]

_MISSING = object()


def is_number(v: Any) -> bool:
    """A real number that is not a bool (YAML's ``true`` is no gain).

    Parameters
    ----------
    v : Any
        The value to test.

    Returns
    -------
    bool
        True when ``v`` is a :class:`numbers.Real` and not a ``bool``; NaN and
        infinities count as numbers here (finiteness is checked elsewhere).

    Examples
    --------
    >>> is_number(2), is_number(2.5), is_number(True), is_number("2")
    (True, True, False, False)
    """
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def is_list(v: Any) -> bool:
    """A sequence that is not a string (nor bytes).

    Parameters
    ----------
    v : Any
        The value to test.

    Returns
    -------
    bool
        True for lists, tuples and other :class:`~collections.abc.Sequence` s
        except ``str`` and ``bytes``.

    Examples
    --------
    >>> is_list([1, 2]), is_list((1,)), is_list("ab")
    (True, True, False)
    """
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes))


def join(path: str, name: str) -> str:
    """The dotted key path ``path.name`` (just ``name`` at the top level).

    Parameters
    ----------
    path : str
        The path of the enclosing section; ``""`` at the top.
    name : str
        The key within that section.

    Returns
    -------
    str
        ``f"{path}.{name}"``, or ``name`` when ``path`` is empty.

    Examples
    --------
    >>> join("control", "gain"), join("", "gain")
    ('control.gain', 'gain')
    """
    return f"{path}.{name}" if path else name


@dataclass
class Context:
    """What reading depends on beyond the mapping itself.

    Parameters
    ----------
    file : str or None, default None
        The file being read, named in :class:`~dpcopt.errors.ScenarioError`
        messages.
    agents : tuple of str or None, default None
        The scenario's agent names; None: agent names are not checked.
    inputs : Mapping, default {}
        Other values the defaults derive from (the section's own business).
    checking : bool, default False
        A load-time check, when some inputs are not known yet.
    code : bool, default False
        Errors name attributes (``TypeError`` / ``ValueError``) rather than
        file keys (``ScenarioError``).
    root : Values or None, default None
        The top section's values read so far (:attr:`dimension` reads
        ``root["dimension"]``).

    Examples
    --------
    >>> Context(file="s.yaml").dimension
    2
    >>> Context(code=True).fail("gain", "expected a number", "x", TypeError)
    Traceback (most recent call last):
    ...
    TypeError: gain: expected a number (got 'x')
    """

    file: str | None = None
    agents: tuple[str, ...] | None = None
    inputs: Mapping[str, Any] = field(default_factory=dict)
    checking: bool = False
    code: bool = False
    root: Values | None = None

    @property
    def dimension(self) -> int:
        """The scenario's dimension from ``root`` (2 when unknown)."""
        return int((self.root or {}).get("dimension") or 2)

    def fail(self, path: str, reason: str, value: Any = _MISSING, exc: type = ValueError) -> None:
        """Raise the error for a bad value at ``path``; never returns.

        Parameters
        ----------
        path : str
            The dotted key path (or attribute name) of the bad value.
        reason : str
            What was expected, e.g. ``"expected a number > 0"``.
        value : Any, optional
            The offending value, shown in the message; omitted: no value shown.
        exc : type, default ValueError
            The exception class raised when :attr:`code` is set.

        Raises
        ------
        ScenarioError
            When reading a file (``code`` is False), naming ``file``, ``path``
            and ``value``.
        TypeError or ValueError
            ``exc``, when checking code values (``code`` is True).

        Examples
        --------
        >>> Context(file="s.yaml").fail("ctl.gain", "expected a number > 0", 0)
        Traceback (most recent call last):
        ...
        dpcopt.errors.ScenarioError: s.yaml: ctl.gain: expected a number > 0 (got 0)
        """
        if self.code:
            got = "" if value is _MISSING else f" (got {value!r})"
            raise exc(f"{path}: {reason}{got}")
        shown = {} if value is _MISSING else {"value": value}
        raise ScenarioError(reason, file=self.file, key=path, **shown)


class Values(dict):
    """A section read: every key (defaults filled in), plus ``given``, the keys the file set.

    Examples
    --------
    >>> v = Values()
    >>> v["gain"] = 1.0
    >>> v.given.add("gain")
    >>> dict(v), v.given
    ({'gain': 1.0}, {'gain'})
    """

    def __init__(self) -> None:
        super().__init__()
        self.given: set[str] = set()


@dataclass(frozen=True)
class Key:
    """One key: ``default`` is a constant or ``derive(values, ctx)`` of the keys before it.

    Attributes
    ----------
    name : str
        The key's name in the mapping.
    type : Any
        Its type: a scalar type (:class:`Number`, :class:`Choice`, ...), or a
        structured one (:class:`Section`, :class:`ListOf`, ...); anything with
        ``read(value, path, ctx)`` and ``text``.
    doc : str
        Its meaning, one sentence, for the documentation table.
    default : Any, default None
        The value when the key is absent or null (lists and dicts are copied).
    derive : callable or None, default None
        ``derive(values, ctx)``: the default computed from the keys read before
        this one; overrides ``default``.
    shown : str or None, default None
        The default as the docs show it; None: the constant ``default``.
    required : bool, default False
        The key must be present (reading raises "missing key" otherwise).

    Examples
    --------
    >>> k = Key("gain", Number(low=0), "a gain", default=1.0)
    >>> k.default_for(Values(), Context()), k.default_text
    (1.0, '`1.0`')
    """

    name: str
    type: Any
    doc: str
    default: Any = None
    derive: Callable[[Values, Context], Any] | None = None
    shown: str | None = None  # the default as the docs show it; None: the constant
    required: bool = False

    def default_for(self, values: Values, ctx: Context) -> Any:
        """The value this key takes when absent.

        Parameters
        ----------
        values : Values
            The section's values read so far (what ``derive`` may use).
        ctx : Context
            The reading context, passed to ``derive``.

        Returns
        -------
        Any
            ``derive(values, ctx)`` when set, else ``default`` (a fresh copy
            when it is a list or a dict).

        Examples
        --------
        >>> k = Key("pins", ListOf(Text()), "pins", default=[])
        >>> k.default_for(Values(), Context()) is k.default
        False
        """
        if self.derive is not None:
            return self.derive(values, ctx)
        d = self.default  # a fresh copy of a list or dict: the caller may fill it in
        return type(d)(d) if isinstance(d, (list, dict)) else d

    @property
    def default_text(self) -> str:
        """The default as the docs show it: ``shown``, ``required`` or the constant."""
        if self.shown is not None:
            return self.shown
        if self.required:
            return "required"
        v = self.default
        text = "null" if v is None else str(v).lower() if isinstance(v, bool) else f"{v}"
        return f"`{text}`"


@dataclass(frozen=True)
class Rule:
    """A relation between keys; ``test(values, ctx)`` gives the reason it fails, or None.

    Attributes
    ----------
    key : str
        The key the error names (with its value, unless ``test`` returns a
        ``(reason, value)`` pair).
    test : callable
        ``test(values, ctx)``: None when the rule holds, else the reason (a
        string) or ``(reason, value to show)``.
    needs : tuple of str, default ()
        Keys that must all be non-null for the rule to apply.
    given : tuple of str, default ()
        Keys the file (or the code) must have set for the rule to apply.

    Examples
    --------
    >>> low = Key("low", Number(), "low", default=0.0)
    >>> high = Key("high", Number(), "high", default=1.0)
    >>> rule = Rule("high", lambda v, ctx: None if v["high"] > v["low"] else "expected > low")
    >>> Section((low, high), rules=(rule,)).read({"high": -1}, "r", Context(file="s.yaml"))
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.yaml: r.high: expected > low (got -1.0)
    """

    key: str
    test: Callable[[Values, Context], str | tuple[str, Any] | None]
    needs: tuple[str, ...] = ()
    given: tuple[str, ...] = ()


# -- scalar types: problem(value, ctx) -> (exception class, reason) or None ------------


class _Scalar:
    text = ""

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        raise NotImplementedError

    def convert(self, v: Any) -> Any:
        return v

    def read(self, v: Any, path: str, ctx: Context) -> Any:
        bad = self.problem(v, ctx)
        if bad:
            ctx.fail(path, bad[1], v, bad[0])
        return self.convert(v)


@dataclass(frozen=True)
class Number(_Scalar):
    """A finite number ``>= low`` (``> low`` when ``above``); read as a float.

    Attributes
    ----------
    low : float or None, default None
        The lower bound; None: any finite number.
    above : bool, default False
        The bound is strict (``> low``).

    Examples
    --------
    >>> Number(low=0, above=True).problem(0, Context())
    (<class 'ValueError'>, 'expected a number > 0')
    >>> Number().problem(True, Context())
    (<class 'TypeError'>, 'expected a finite number')
    >>> Number(low=0).text, Number().convert(3)
    ('number >= 0', 3.0)
    """

    low: float | None = None
    above: bool = False

    @property
    def text(self) -> str:
        return (
            "number" if self.low is None else f"number {'>' if self.above else '>='} {self.low:g}"
        )

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(exception class, reason)``, or None when it is fine.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context (unused here).

        Returns
        -------
        tuple of (type, str) or None
            ``TypeError`` for a non-number (or a bool), ``ValueError`` for a
            non-finite number or one below the bound.

        Examples
        --------
        >>> Number(low=1).problem(float("nan"), Context())
        (<class 'ValueError'>, 'expected a finite number')
        """
        if not is_number(v):
            return TypeError, "expected a finite number"
        if not math.isfinite(v):
            return ValueError, "expected a finite number"
        if self.low is not None and (v < self.low or (self.above and v == self.low)):
            return ValueError, f"expected a number {'>' if self.above else '>='} {self.low:g}"
        return None

    def convert(self, v: Any) -> float:
        """The checked value as a float.

        Parameters
        ----------
        v : Any
            A value :meth:`problem` accepted.

        Returns
        -------
        float
            ``float(v)``.

        Examples
        --------
        >>> Number().convert(2)
        2.0
        """
        return float(v)


@dataclass(frozen=True)
class Integer(_Scalar):
    """An integer (not a bool) ``>= low``, or one of ``options`` when given.

    Attributes
    ----------
    low : int, default 0
        The smallest value allowed.
    options : tuple of int, default ()
        The allowed values; empty: any integer ``>= low``.

    Examples
    --------
    >>> Integer(low=1).problem(0, Context())
    (<class 'ValueError'>, 'expected an integer >= 1')
    >>> Integer(options=(2, 3)).problem(4, Context())
    (<class 'ValueError'>, 'expected 2 or 3')
    >>> Integer().problem(1.0, Context())
    (<class 'TypeError'>, 'expected an integer >= 0')
    """

    low: int = 0
    options: tuple[int, ...] = ()

    @property
    def text(self) -> str:
        if self.options:
            return " or ".join(str(o) for o in self.options)
        return f"integer >= {self.low}"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(exception class, reason)``, or None when it is fine.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context (unused here).

        Returns
        -------
        tuple of (type, str) or None
            ``TypeError`` for a non-integer (or a bool), ``ValueError`` for one
            not in ``options`` or below ``low``.

        Examples
        --------
        >>> Integer().problem(3, Context()) is None
        True
        """
        if not isinstance(v, numbers.Integral) or isinstance(v, bool):
            return TypeError, f"expected {self.text if self.options else 'an ' + self.text}"
        if self.options and v not in self.options:
            return ValueError, f"expected {self.text}"
        if v < self.low:
            return ValueError, f"expected an integer >= {self.low}"
        return None

    def convert(self, v: Any) -> int:
        """The checked value as an int.

        Parameters
        ----------
        v : Any
            A value :meth:`problem` accepted.

        Returns
        -------
        int
            ``int(v)``.

        Examples
        --------
        >>> import numpy as np
        >>> type(Integer().convert(np.int64(2)))
        <class 'int'>
        """
        return int(v)


class Flag(_Scalar):
    """A boolean: ``true`` or ``false`` (no numbers, no strings).

    Examples
    --------
    >>> Flag().problem(True, Context()) is None, Flag().problem(1, Context())
    (True, (<class 'TypeError'>, 'expected true or false'))
    """

    text = "true or false"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(TypeError, reason)`` unless it is a bool, else None.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context (unused here).

        Returns
        -------
        tuple of (type, str) or None
            None for ``True`` / ``False``.

        Examples
        --------
        >>> Flag().problem("yes", Context())
        (<class 'TypeError'>, 'expected true or false')
        """
        return None if isinstance(v, bool) else (TypeError, "expected true or false")


@dataclass(frozen=True)
class Choice(_Scalar):
    """One of a fixed set of words.

    Attributes
    ----------
    options : tuple of str
        The allowed values.

    Examples
    --------
    >>> Choice(("euler", "rk4")).problem("rk2", Context())
    (<class 'ValueError'>, 'expected one of euler, rk4')
    >>> Choice(("euler", "rk4")).text
    '`euler`, `rk4`'
    """

    options: tuple[str, ...]

    @property
    def text(self) -> str:
        return ", ".join(f"`{o}`" for o in self.options)

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(ValueError, reason)`` unless it is an option, else None.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context (unused here).

        Returns
        -------
        tuple of (type, str) or None
            None when ``v`` is a string in ``options``.

        Examples
        --------
        >>> Choice(("a", "b")).problem("a", Context()) is None
        True
        """
        ok = isinstance(v, str) and v in self.options
        return None if ok else (ValueError, f"expected one of {', '.join(self.options)}")


class Text(_Scalar):
    """A non-empty string.

    Examples
    --------
    >>> Text().problem("", Context())
    (<class 'TypeError'>, 'expected a non-empty string')
    """

    text = "text"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(TypeError, reason)`` unless a non-empty string, else None.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context (unused here).

        Returns
        -------
        tuple of (type, str) or None
            None for a non-empty string.

        Examples
        --------
        >>> Text().problem("a", Context()) is None
        True
        """
        ok = isinstance(v, str) and v != ""
        return None if ok else (TypeError, "expected a non-empty string")


class Agent(_Scalar):
    """An agent's name: a non-empty string, one of ``ctx.agents`` when those are known.

    Examples
    --------
    >>> Agent().problem("c", Context(agents=("a", "b")))
    (<class 'ValueError'>, 'unknown agent (expected one of a, b)')
    """

    text = "agent name"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(exception class, reason)``, or None when it is fine.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context; ``ctx.agents`` (when not None) lists the
            names allowed.

        Returns
        -------
        tuple of (type, str) or None
            ``TypeError`` for an empty or non-string value, ``ValueError`` for
            an unknown name.

        Examples
        --------
        >>> Agent().problem("c", Context()) is None
        True
        """
        if not isinstance(v, str) or not v:
            return TypeError, "expected a non-empty string"
        if ctx.agents is not None and v not in ctx.agents:
            return ValueError, f"unknown agent (expected one of {', '.join(ctx.agents)})"
        return None


@dataclass(frozen=True)
class Vector(_Scalar):
    """A list of finite numbers, of a length in ``sizes`` (``"d"``: the dimension).

    Attributes
    ----------
    sizes : tuple, default ("d",)
        The allowed lengths: ints, or ``"d"`` for the scenario's dimension
        (``ctx.dimension``, 2 when unknown).

    Examples
    --------
    >>> Vector().problem([1, 2, 3], Context())
    (<class 'ValueError'>, 'expected a list of 2 finite numbers')
    >>> Vector(sizes=(2, 3)).convert([1, 2, 3])
    [1.0, 2.0, 3.0]
    """

    sizes: tuple[Any, ...] = ("d",)

    @property
    def text(self) -> str:
        return "[x, y]" if self.sizes == (2,) else "[x, y] or [x, y, z]"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        """What is wrong with ``v``: ``(ValueError, reason)``, or None when it is fine.

        Parameters
        ----------
        v : Any
            The raw value.
        ctx : Context
            The reading context; ``ctx.dimension`` resolves ``"d"``.

        Returns
        -------
        tuple of (type, str) or None
            None for a list (not a string) of finite numbers of an allowed length.

        Examples
        --------
        >>> Vector().problem([0, 1.5], Context()) is None
        True
        """
        sizes = sorted({ctx.dimension if s == "d" else s for s in self.sizes})
        if not is_list(v) or len(v) not in sizes or not all(_finite(x) for x in v):
            want = " or ".join(str(s) for s in sizes)
            return ValueError, f"expected a list of {want} finite numbers"
        return None

    def convert(self, v: Any) -> list[float]:
        """The checked value as a list of floats.

        Parameters
        ----------
        v : Any
            A value :meth:`problem` accepted.

        Returns
        -------
        list of float
            Each entry converted with ``float``.

        Examples
        --------
        >>> Vector().convert((1, 2))
        [1.0, 2.0]
        """
        return [float(x) for x in v]


def _finite(x: Any) -> bool:
    return is_number(x) and math.isfinite(x)


# -- structured types ------------------------------------------------------------------


@dataclass(frozen=True)
class PerAgent:
    """``{agent: value}`` for some of the scenario's agents.

    Attributes
    ----------
    item : Any, default Vector()
        The type of each value (anything with ``read(value, path, ctx)``).

    Examples
    --------
    >>> PerAgent().read({"a": [0, 1]}, "start", Context(agents=("a", "b")))
    {'a': [0.0, 1.0]}
    """

    item: Any = Vector()

    @property
    def text(self) -> str:
        return f"agent: {self.item.text}"

    def read(self, v: Any, path: str, ctx: Context) -> dict[str, Any]:
        """Check and convert a mapping from agent names to values.

        Parameters
        ----------
        v : Any
            The raw value: a mapping from (some of) ``ctx.agents`` to items.
        path : str
            Its dotted key path, for error messages.
        ctx : Context
            The reading context; ``ctx.agents`` (when not None) lists the
            names allowed.

        Returns
        -------
        dict of str to Any
            Each agent's item read with ``item.read``; keys as strings.

        Raises
        ------
        ScenarioError or TypeError or ValueError
            Through :meth:`Context.fail`: ``v`` is not a mapping, names an
            unknown agent, or holds a bad item.

        Examples
        --------
        >>> PerAgent().read({"c": [0, 1]}, "start", Context(file="s.yaml", agents=("a",)))
        Traceback (most recent call last):
        ...
        dpcopt.errors.ScenarioError: s.yaml: start.c: unknown agent (expected one of a) (got 'c')
        """
        if not isinstance(v, Mapping):
            ctx.fail(path, "expected a mapping from agent names", v, TypeError)
        out = {}
        for who, x in v.items():
            if ctx.agents is not None and who not in ctx.agents:
                ctx.fail(
                    join(path, str(who)),
                    f"unknown agent (expected one of {', '.join(ctx.agents)})",
                    who,
                )
            out[str(who)] = self.item.read(x, join(path, str(who)), ctx)
        return out


@dataclass(frozen=True)
class ListOf:
    """A list of items of one type.

    Attributes
    ----------
    item : Any
        The type of each entry (anything with ``read(value, path, ctx)``).
    what : str, default "a list"
        What the error message says was expected.
    nonempty : bool, default False
        An empty list is an error.
    text : str, default "list"
        The type as the docs show it.

    Examples
    --------
    >>> ListOf(Number()).read([1, 2], "gains", Context())
    [1.0, 2.0]
    """

    item: Any
    what: str = "a list"
    nonempty: bool = False
    text: str = "list"

    def read(self, v: Any, path: str, ctx: Context) -> list[Any]:
        """Check and convert a list, entry by entry.

        Parameters
        ----------
        v : Any
            The raw value.
        path : str
            Its dotted key path; entries are named ``path[i]``.
        ctx : Context
            The reading context.

        Returns
        -------
        list
            Each entry read with ``item.read``.

        Raises
        ------
        ScenarioError or TypeError or ValueError
            Through :meth:`Context.fail`: ``v`` is not a list (or is empty when
            ``nonempty``), or an entry is bad.

        Examples
        --------
        >>> ListOf(Number(), what="a non-empty list", nonempty=True).read(
        ...     [], "gains", Context(file="s.yaml"))
        Traceback (most recent call last):
        ...
        dpcopt.errors.ScenarioError: s.yaml: gains: expected a non-empty list (got [])
        """
        if not is_list(v) or (self.nonempty and not v):
            ctx.fail(path, f"expected {self.what}", v, TypeError)
        return [self.item.read(x, f"{path}[{i}]", ctx) for i, x in enumerate(v)]


@dataclass(frozen=True)
class Section:
    """A mapping with known keys; ``one_of``: exactly one of these keys must be set.

    Attributes
    ----------
    keys : tuple of Key
        The keys, in reading order (a derived default sees the keys before it).
    one_of : tuple of str, default ()
        Exactly one of these keys must be set (non-null); empty: no such rule.
    rules : tuple of Rule, default ()
        Relations between keys, checked after all keys are read.
    text : str, default "mapping"
        The type as the docs show it.

    Examples
    --------
    >>> s = Section((Key("gain", Number(), "a gain", default=1.0),))
    >>> v = s.read({}, "ctl", Context())
    >>> dict(v), v.given
    ({'gain': 1.0}, set())
    """

    keys: tuple[Key, ...]
    one_of: tuple[str, ...] = ()
    rules: tuple[Rule, ...] = ()
    text: str = "mapping"

    def key(self, name: str) -> Key:
        """The key called ``name``.

        Parameters
        ----------
        name : str
            The key's name.

        Returns
        -------
        Key
            The first key of that name.

        Raises
        ------
        StopIteration
            When the section has no such key.

        Examples
        --------
        >>> Section((Key("gain", Number(), "a gain"),)).key("gain").doc
        'a gain'
        """
        return next(k for k in self.keys if k.name == name)

    def read(self, v: Any, path: str, ctx: Context, into: Values | None = None) -> Values:
        """Check a mapping against the keys, fill in the defaults, check the rules.

        Parameters
        ----------
        v : Any
            The raw value: a mapping whose keys are all in ``keys``.
        path : str
            Its dotted key path (``""`` at the top), for error messages.
        ctx : Context
            The reading context.
        into : Values or None, default None
            Fill this in (so ``ctx.root`` can see the values as they are
            read); None: a new :class:`Values`.

        Returns
        -------
        Values
            Every key: the value read, or (absent or null) its default; a
            sub-section with a dict default is read from ``{}``. ``given``
            holds the keys ``v`` set.

        Raises
        ------
        ScenarioError or TypeError or ValueError
            Through :meth:`Context.fail`: ``v`` is not a mapping, has an
            unknown key, breaks ``one_of``, lacks a required key, holds a bad
            value, or breaks a rule.

        Examples
        --------
        >>> s = Section((Key("gain", Number(), "a gain", default=1.0),))
        >>> s.read({"gian": 2}, "ctl", Context(file="s.yaml"))
        Traceback (most recent call last):
        ...
        dpcopt.errors.ScenarioError: s.yaml: ctl.gian: unknown key (expected one of gain) (got 'gian')
        """
        if not isinstance(v, Mapping):
            ctx.fail(path, "expected a mapping", v, TypeError)
        names = [k.name for k in self.keys]
        for name in v:
            if name not in names:
                expected = ", ".join(sorted(names))
                ctx.fail(join(path, str(name)), f"unknown key (expected one of {expected})", name)
        if self.one_of and sum(v.get(n) is not None for n in self.one_of) != 1:
            ctx.fail(path, f"expected exactly one of {', '.join(self.one_of)}", sorted(v))
        out = Values() if into is None else into
        for key in self.keys:
            raw = v.get(key.name)
            if raw is None:
                if key.required:
                    ctx.fail(join(path, key.name), "missing key")
                if isinstance(key.type, Section) and isinstance(key.default, dict):
                    out[key.name] = key.type.read({}, join(path, key.name), ctx)
                else:
                    out[key.name] = key.default_for(out, ctx)
            else:
                out.given.add(key.name)
                out[key.name] = key.type.read(raw, join(path, key.name), ctx)
        _apply_rules(self.rules, out, path, ctx)
        return out


def _apply_rules(rules: Sequence[Rule], out: Values, path: str, ctx: Context) -> None:
    for rule in rules:
        if any(out.get(n) is None for n in rule.needs) or not set(rule.given) <= out.given:
            continue
        found = rule.test(out, ctx)  # a reason, or (reason, the value to show)
        if found:
            reason, value = found if isinstance(found, tuple) else (found, out.get(rule.key))
            ctx.fail(join(path, rule.key), reason, value)


@dataclass(frozen=True)
class Forms:
    """One of several shapes: a word in ``words``, or a mapping whose ``forms`` tag picks its
    section (the first tag present wins; ``fallback`` when none is).

    Attributes
    ----------
    forms : tuple of (tuple of str, Section)
        ``(tags, section)`` pairs: a mapping holding one of ``tags`` is read
        with ``section``, and its values get ``form = tags[0]``.
    words : tuple of str, default ()
        Plain words accepted as they are.
    fallback : Section or None, default None
        The section for a mapping with none of the tags; None: such a mapping
        is an error.
    text : str, default "mapping"
        The type as the docs show it.

    Examples
    --------
    >>> circle = Section((Key("circle", Number(), "radius"),))
    >>> f = Forms(forms=((("circle",), circle),), words=("fixed",))
    >>> f.read("fixed", "ref", Context()), dict(f.read({"circle": 2}, "ref", Context()))
    ('fixed', {'circle': 2.0, 'form': 'circle'})
    """

    forms: tuple[tuple[tuple[str, ...], Section], ...]
    words: tuple[str, ...] = ()
    fallback: Section | None = None
    text: str = "mapping"

    def read(self, v: Any, path: str, ctx: Context) -> Any:
        """Read ``v`` as whichever form it takes.

        Parameters
        ----------
        v : Any
            The raw value: one of ``words``, or a mapping.
        path : str
            Its dotted key path, for error messages.
        ctx : Context
            The reading context.

        Returns
        -------
        str or Values
            The word itself, or the mapping read by its form's section (with
            ``"form"`` set to the form's first tag; not set for ``fallback``).

        Raises
        ------
        ScenarioError or TypeError or ValueError
            Through :meth:`Context.fail`: ``v`` matches no form, or its
            section rejects it.

        Examples
        --------
        >>> f = Forms(forms=((("circle",), Section(())),), words=("fixed",))
        >>> f.read("moving", "ref", Context(file="s.yaml"))
        Traceback (most recent call last):
        ...
        dpcopt.errors.ScenarioError: s.yaml: ref: expected fixed, or a mapping with one of circle (got 'moving')
        """
        if isinstance(v, str) and v in self.words:
            return v
        if isinstance(v, Mapping):
            for tags, section in self.forms:
                hit = next((t for t in tags if t in v), None)
                if hit is not None:
                    out = section.read(v, path, ctx)
                    out["form"] = tags[0]
                    return out
            if self.fallback is not None:
                return self.fallback.read(v, path, ctx)
        tags = [t for tags, _ in self.forms for t in tags]
        words = f"{', '.join(self.words)}, or " if self.words else ""
        ctx.fail(path, f"expected {words}a mapping with one of {', '.join(tags)}", v)


# -- code values and docs --------------------------------------------------------------


def check_code(section: Section, given: Mapping[str, Any], ctx: Context | None = None) -> Values:
    """Check and complete the keys of ``section`` named in ``given`` (code values).

    ``None`` takes the key's default. Only scalar keys and the rules among
    them apply; errors are ``TypeError`` / ``ValueError`` naming the attribute.

    Parameters
    ----------
    section : Section
        The schema.
    given : Mapping of str to Any
        Attribute values set in code; keys of ``section`` not named here are
        skipped (and so are rules on them or needing them).
    ctx : Context or None, default None
        The context; None: ``Context(code=True)``. Its ``root`` is set to the
        values being built.

    Returns
    -------
    Values
        The keys named in ``given``, converted (or defaulted when None);
        ``given`` holds those that were not None.

    Raises
    ------
    TypeError or ValueError
        A value of the wrong type or out of range, or a broken rule (with the
        default context).

    Examples
    --------
    >>> s = Section((Key("gain", Number(low=0), "a gain", default=1.0),))
    >>> dict(check_code(s, {"gain": None})), dict(check_code(s, {"gain": 3}))
    ({'gain': 1.0}, {'gain': 3.0})
    >>> check_code(s, {"gain": -1})
    Traceback (most recent call last):
    ...
    ValueError: gain: expected a number >= 0 (got -1)
    """
    ctx = Context(code=True) if ctx is None else ctx
    out = Values()
    ctx.root = out
    for key in section.keys:
        if key.name not in given:
            continue
        v = given[key.name]
        if v is None:
            out[key.name] = key.default_for(out, ctx)
        else:
            out.given.add(key.name)
            out[key.name] = key.type.read(v, key.name, ctx)
    rules = [r for r in section.rules if r.key in out and set(r.needs) <= set(out)]
    _apply_rules(rules, out, "", ctx)
    return out


def markdown_rows(section: Section, prefix: str = "") -> list[str]:
    """``| key | value | default | meaning |`` rows, sub-sections expanded as ``a.b``.

    Parameters
    ----------
    section : Section
        The schema to document.
    prefix : str, default ""
        Prepended to each key name (``"a."`` for the keys of sub-section ``a``).

    Returns
    -------
    list of str
        One Markdown table row per key, in order, each sub-section's rows
        right after its own.

    Examples
    --------
    >>> markdown_rows(Section((Key("gain", Number(low=0), "a gain", default=1.0),)))
    ['| `gain` | number >= 0 | `1.0` | a gain |']
    """
    rows = []
    for key in section.keys:
        name = prefix + key.name
        rows.append(f"| `{name}` | {key.type.text} | {key.default_text} | {key.doc} |")
        if isinstance(key.type, Section):
            rows += markdown_rows(key.type, name + ".")
    return rows
