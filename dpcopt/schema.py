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
    """A real number that is not a bool (YAML's ``true`` is no gain)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def is_list(v: Any) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes))


def join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


@dataclass
class Context:
    """What reading depends on beyond the mapping itself.

    ``agents``: the scenario's agent names (None: names are not checked);
    ``inputs``: other values the defaults derive from (the section's own
    business); ``checking``: a load-time check, when some inputs are not
    known yet; ``code``: errors name attributes (``TypeError`` /
    ``ValueError``) rather than file keys; ``root``: the top section's
    values read so far.
    """

    file: str | None = None
    agents: tuple[str, ...] | None = None
    inputs: Mapping[str, Any] = field(default_factory=dict)
    checking: bool = False
    code: bool = False
    root: Values | None = None

    @property
    def dimension(self) -> int:
        return int((self.root or {}).get("dimension") or 2)

    def fail(self, path: str, reason: str, value: Any = _MISSING, exc: type = ValueError) -> None:
        if self.code:
            got = "" if value is _MISSING else f" (got {value!r})"
            raise exc(f"{path}: {reason}{got}")
        shown = {} if value is _MISSING else {"value": value}
        raise ScenarioError(reason, file=self.file, key=path, **shown)


class Values(dict):
    """A section read: every key (defaults filled in), plus ``given``, the keys the file set."""

    def __init__(self) -> None:
        super().__init__()
        self.given: set[str] = set()


@dataclass(frozen=True)
class Key:
    """One key: ``default`` is a constant or ``derive(values, ctx)`` of the keys before it."""

    name: str
    type: Any
    doc: str
    default: Any = None
    derive: Callable[[Values, Context], Any] | None = None
    shown: str | None = None  # the default as the docs show it; None: the constant
    required: bool = False

    def default_for(self, values: Values, ctx: Context) -> Any:
        if self.derive is not None:
            return self.derive(values, ctx)
        d = self.default  # a fresh copy of a list or dict: the caller may fill it in
        return type(d)(d) if isinstance(d, (list, dict)) else d

    @property
    def default_text(self) -> str:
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

    The error names ``key`` (and its value). ``needs``: keys that must all be
    present for the rule to apply; ``given``: keys the file must have set.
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
    """A finite number ``>= low`` (``> low`` when ``above``)."""

    low: float | None = None
    above: bool = False

    @property
    def text(self) -> str:
        return (
            "number" if self.low is None else f"number {'>' if self.above else '>='} {self.low:g}"
        )

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        if not is_number(v):
            return TypeError, "expected a finite number"
        if not math.isfinite(v):
            return ValueError, "expected a finite number"
        if self.low is not None and (v < self.low or (self.above and v == self.low)):
            return ValueError, f"expected a number {'>' if self.above else '>='} {self.low:g}"
        return None

    def convert(self, v: Any) -> float:
        return float(v)


@dataclass(frozen=True)
class Integer(_Scalar):
    low: int = 0
    options: tuple[int, ...] = ()

    @property
    def text(self) -> str:
        if self.options:
            return " or ".join(str(o) for o in self.options)
        return f"integer >= {self.low}"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        if not isinstance(v, numbers.Integral) or isinstance(v, bool):
            return TypeError, f"expected {self.text if self.options else 'an ' + self.text}"
        if self.options and v not in self.options:
            return ValueError, f"expected {self.text}"
        if v < self.low:
            return ValueError, f"expected an integer >= {self.low}"
        return None

    def convert(self, v: Any) -> int:
        return int(v)


class Flag(_Scalar):
    text = "true or false"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        return None if isinstance(v, bool) else (TypeError, "expected true or false")


@dataclass(frozen=True)
class Choice(_Scalar):
    options: tuple[str, ...]

    @property
    def text(self) -> str:
        return ", ".join(f"`{o}`" for o in self.options)

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        ok = isinstance(v, str) and v in self.options
        return None if ok else (ValueError, f"expected one of {', '.join(self.options)}")


class Text(_Scalar):
    text = "text"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        ok = isinstance(v, str) and v != ""
        return None if ok else (TypeError, "expected a non-empty string")


class Agent(_Scalar):
    text = "agent name"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        if not isinstance(v, str) or not v:
            return TypeError, "expected a non-empty string"
        if ctx.agents is not None and v not in ctx.agents:
            return ValueError, f"unknown agent (expected one of {', '.join(ctx.agents)})"
        return None


@dataclass(frozen=True)
class Vector(_Scalar):
    """A list of finite numbers, of a length in ``sizes`` (``"d"``: the dimension)."""

    sizes: tuple[Any, ...] = ("d",)

    @property
    def text(self) -> str:
        return "[x, y]" if self.sizes == (2,) else "[x, y] or [x, y, z]"

    def problem(self, v: Any, ctx: Context) -> tuple[type, str] | None:
        sizes = sorted({ctx.dimension if s == "d" else s for s in self.sizes})
        if not is_list(v) or len(v) not in sizes or not all(_finite(x) for x in v):
            want = " or ".join(str(s) for s in sizes)
            return ValueError, f"expected a list of {want} finite numbers"
        return None

    def convert(self, v: Any) -> list[float]:
        return [float(x) for x in v]


def _finite(x: Any) -> bool:
    return is_number(x) and math.isfinite(x)


# -- structured types ------------------------------------------------------------------


@dataclass(frozen=True)
class PerAgent:
    """``{agent: value}`` for some of the scenario's agents."""

    item: Any = Vector()

    @property
    def text(self) -> str:
        return f"agent: {self.item.text}"

    def read(self, v: Any, path: str, ctx: Context) -> dict[str, Any]:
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
    item: Any
    what: str = "a list"
    nonempty: bool = False
    text: str = "list"

    def read(self, v: Any, path: str, ctx: Context) -> list[Any]:
        if not is_list(v) or (self.nonempty and not v):
            ctx.fail(path, f"expected {self.what}", v, TypeError)
        return [self.item.read(x, f"{path}[{i}]", ctx) for i, x in enumerate(v)]


@dataclass(frozen=True)
class Section:
    """A mapping with known keys; ``one_of``: exactly one of these keys must be set."""

    keys: tuple[Key, ...]
    one_of: tuple[str, ...] = ()
    rules: tuple[Rule, ...] = ()
    text: str = "mapping"

    def key(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)

    def read(self, v: Any, path: str, ctx: Context, into: Values | None = None) -> Values:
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
    section (the first tag present wins; ``fallback`` when none is)."""

    forms: tuple[tuple[tuple[str, ...], Section], ...]
    words: tuple[str, ...] = ()
    fallback: Section | None = None
    text: str = "mapping"

    def read(self, v: Any, path: str, ctx: Context) -> Any:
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
    """``| key | value | default | meaning |`` rows, sub-sections expanded as ``a.b``."""
    rows = []
    for key in section.keys:
        name = prefix + key.name
        rows.append(f"| `{name}` | {key.type.text} | {key.default_text} | {key.doc} |")
        if isinstance(key.type, Section):
            rows += markdown_rows(key.type, name + ".")
    return rows
