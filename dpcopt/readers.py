"""Read every input file the same way: regular files only, bounded in size, strict parsers.

Every reader of the project (scenarios, maps, ``.scen`` files, plans,
topologies) goes through :func:`read_input_text`, so that a FIFO, a device
such as ``/dev/zero`` or a directory is bad input at once instead of a hang,
and a file larger than :data:`MAX_INPUT_BYTES` is refused before it fills the
memory. Structured text is parsed by :func:`parse_yaml` and :func:`parse_json`:

- a key repeated in one mapping is an error naming both lines (YAML and JSON
  would otherwise keep the last value silently);
- YAML floats follow YAML 1.2 and JSON: ``1e0`` and ``1.0e12`` are numbers
  (PyYAML's YAML 1.1 resolver reads them as strings).
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from dpcopt.errors import InputError, ScenarioError

__all__ = ["MAX_INPUT_BYTES", "read_input_text", "parse_yaml", "parse_json", "StrictLoader"]

MAX_INPUT_BYTES = 64 * 1024 * 1024
"""The largest input file read (64 MiB): a map of the largest allowed size is about 8 MiB."""


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_input_text(
    path: str | Path,
    *,
    key: str = "file",
    error: type[InputError] = ScenarioError,
    max_bytes: int = MAX_INPUT_BYTES,
) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes`` bytes.

    Parameters
    ----------
    path : str or Path
        The file to read.
    key : str, default "file"
        The key that named the file (``map.file``, ``agents.scen``...), for the message.
    error : type of InputError, default ScenarioError
        The error raised (``ScenarioError`` for scenario files, ``PlanError`` for plans).
    max_bytes : int, default MAX_INPUT_BYTES
        The largest size accepted, in bytes (64 MiB).

    Returns
    -------
    str
        The decoded text.

    Raises
    ------
    InputError
        The file is missing, is not a regular file (a FIFO, a device, a
        directory), is larger than ``max_bytes``, or is not UTF-8 text.

    Examples
    --------
    >>> read_input_text("/dev/null")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: /dev/null: file: is a character device, expected a regular file
    """
    path = Path(path)
    where = {"file": str(path), "key": key}
    try:
        # stat before open: opening a FIFO blocks until a writer appears.
        info = os.stat(path)
    except FileNotFoundError:
        raise error("file not found", **where, value=str(path)) from None
    except OSError as exc:
        raise error(f"cannot read ({exc.strerror or exc.__class__.__name__})", **where) from None
    if not stat.S_ISREG(info.st_mode):
        raise error(f"is {_kind(info.st_mode)}, expected a regular file", **where)
    if info.st_size > max_bytes:
        raise error(
            f"is {info.st_size} bytes, more than the {max_bytes} bytes an input may have", **where
        )
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)  # the file may grow between stat and read
    except OSError as exc:
        raise error(f"cannot read ({exc.strerror or exc.__class__.__name__})", **where) from None
    if len(data) > max_bytes:
        raise error(f"is more than the {max_bytes} bytes an input may have", **where)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"is not UTF-8 text (byte {exc.start})", **where) from None


# -- YAML ----------------------------------------------------------------------
# YAML 1.2 core schema floats (as JSON writes them): 1e0, 1.0e12, -2.5E-3, .5, 1.
_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats and no repeated keys.

    ``1e0`` reads as a float (YAML 1.1 reads it as a string); a key repeated in
    one mapping is an error naming both lines (``<<`` merges are exempt). Use it
    through :func:`parse_yaml`.

    Examples
    --------
    >>> import yaml
    >>> yaml.load("r: 1e0", Loader=StrictLoader)
    {'r': 1.0}
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        """Build a mapping, refusing a key repeated within it.

        Parameters
        ----------
        node : yaml.MappingNode
            The node being constructed.
        deep : bool, default False
            Passed on to :meth:`yaml.SafeLoader.construct_mapping`.

        Returns
        -------
        dict

        Raises
        ------
        yaml.constructor.ConstructorError
            For a repeated key, naming the lines of both occurrences.

        Examples
        --------
        >>> import yaml
        >>> yaml.load("a: 1\\na: 2", Loader=StrictLoader)
        Traceback (most recent call last):
        ...
        yaml.constructor.ConstructorError: duplicate key 'a' at lines 1 and 2
        ...
        """
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # "<<" merges may override on purpose
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:
                continue  # an unhashable key: SafeLoader reports it below
            line = key_node.start_mark.line + 1
            if first is not None:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"duplicate key {key!r} at lines {first} and {line}",
                    key_node.start_mark,
                )
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def parse_yaml(text: str, *, file: str | None = None, key: str = "file") -> Any:
    """Parse YAML with :class:`StrictLoader`; errors name the file and line.

    Parameters
    ----------
    text : str
        The YAML document.
    file : str or None
        The file's path, named in error messages.
    key : str, default "file"
        The key named in error messages.

    Returns
    -------
    object
        The document: dicts, lists, str, int, float, bool or None.

    Raises
    ------
    ScenarioError
        For a syntax error, a repeated key or nesting too deep for the parser.

    Examples
    --------
    >>> parse_yaml("separation: 1e0\\nduration: 1.0e12\\n")
    {'separation': 1.0, 'duration': 1000000000000.0}
    >>> parse_yaml("moves: 4\\nmoves: 8\\n", file="s.yaml")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.yaml: file: YAML error at line 2, column 1: duplicate key 'moves' at lines 1 and 2
    """
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        kind = "error" if isinstance(exc, yaml.constructor.ConstructorError) else "syntax error"
        raise ScenarioError(f"YAML {kind}{where}: {problem}", file=file, key=key) from None
    except RecursionError:
        raise ScenarioError("YAML nested too deeply", file=file, key=key) from None


# -- JSON ----------------------------------------------------------------------
class _Duplicate(Exception):
    def __init__(self, key: str) -> None:
        self.key = key


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _Duplicate(k)
        out[k] = v
    return out


def _duplicate_lines(text: str, key: str) -> tuple[int, int] | None:
    """Lines of the first ``key`` repeated within one object (slow path, for the message only)."""
    stack: list[dict[str, int] | None] = []  # a dict per open object, None per open list
    i, n, expect_key = 0, len(text), False
    while i < n:
        c = text[i]
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            keys = stack[-1] if stack else None
            if expect_key and keys is not None:
                try:
                    name = json.loads(text[i : j + 1])
                except json.JSONDecodeError:
                    name = None
                line = text.count("\n", 0, i) + 1
                if name == key and key in keys:
                    return keys[key], line
                if isinstance(name, str):
                    keys.setdefault(name, line)
            i, expect_key = j + 1, False
            continue
        if c in "{[":
            stack.append({} if c == "{" else None)
            expect_key = c == "{"
        elif c in "}]" and stack:
            stack.pop()
        elif c == ",":
            expect_key = bool(stack) and stack[-1] is not None
        i += 1
    return None


def parse_json(
    text: str,
    *,
    file: str | None = None,
    key: str = "file",
    error: type[InputError] = ScenarioError,
) -> Any:
    """Parse JSON, rejecting a key repeated in one object (naming both lines).

    Parameters
    ----------
    text : str
        The JSON document.
    file : str or None
        The file's path, named in error messages.
    key : str, default "file"
        The key named in error messages.
    error : type of InputError, default ScenarioError
        The error raised.

    Returns
    -------
    object
        The document as :func:`json.loads` returns it.

    Raises
    ------
    InputError
        ``error``, for a syntax error, a repeated key or nesting too deep.

    Examples
    --------
    >>> parse_json('{"moves": 4, "cost": "time"}')
    {'moves': 4, 'cost': 'time'}
    >>> parse_json('{"moves": 4,\\n "moves": 8}', file="s.json")
    Traceback (most recent call last):
    ...
    dpcopt.errors.ScenarioError: s.json: file: duplicate key 'moves' at lines 1 and 2
    """
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as exc:
        raise error(
            f"JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}",
            file=file,
            key=key,
        ) from None
    except _Duplicate as dup:
        lines = _duplicate_lines(text, dup.key)
        where = f" at lines {lines[0]} and {lines[1]}" if lines else ""
        raise error(f"duplicate key {dup.key!r}{where}", file=file, key=key) from None
    except RecursionError:
        raise error("JSON nested too deeply", file=file, key=key) from None
