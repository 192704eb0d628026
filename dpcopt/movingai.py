"""MovingAI benchmark formats: ``.map`` grids and ``.scen`` agent lists.

Format (Stern et al., SoCS 2019): a ``.map`` file has four header lines
(``type octile``, ``height H``, ``width W``, ``map``) then H rows of W
characters; a ``.scen`` file starts with ``version 1`` and has one agent per
line, nine tab-separated fields.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dpcopt.errors import ScenarioError
from dpcopt.readers import read_input_text
from dpcopt.scenario import BLOCKED_CHARS, FREE_CHARS, MAX_CELLS, GridMap

__all__ = ["ScenRow", "parse_map", "read_map", "parse_scen", "read_scen"]


@dataclass(frozen=True)
class ScenRow:
    """One agent of a ``.scen`` file.

    Attributes
    ----------
    line : int
        Its 1-based line number in the file.
    map_name : str
        The map file named on the line (field 2).
    width, height : int
        The map size the line declares (not checked here).
    start, goal : (int, int)
        Cells ``(x, y)``.
    optimal_length : float
        The file's optimal single-agent path length (octile distance).

    Examples
    --------
    >>> ScenRow(2, "m.map", 8, 8, (1, 2), (3, 4), 2.8).goal
    (3, 4)
    """

    line: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


def parse_map(text: str, *, file: str | None = None, name: str = "") -> GridMap:
    """Parse the text of a MovingAI ``.map`` file.

    Parameters
    ----------
    text : str
        The whole file: four header lines, then ``height`` rows of ``width``
        characters (``.``/``G`` free, ``@``/``O``/``T``/``W`` blocked); trailing
        blank lines are ignored.
    file : str or None
        The file's path, named in error messages.
    name : str, default ""
        The map's label (:attr:`GridMap.name`).

    Returns
    -------
    GridMap

    Raises
    ------
    ScenarioError
        For a malformed header, more than ``MAX_CELLS`` cells, a wrong number or
        length of rows, or an unknown character (key ``map``, with the line).

    Examples
    --------
    >>> g = parse_map("type octile\\nheight 2\\nwidth 3\\nmap\\n..@\\n.T.\\n")
    >>> g.to_rows()
    ['..@', '.@.']
    """
    lines = text.splitlines()
    header = [ln.strip() for ln in lines[:4]]

    def fail(msg: str, value: object, line: int) -> ScenarioError:
        return ScenarioError(f"line {line}: {msg}", file=file, key="map", value=value)

    if len(header) < 4:
        raise fail(
            "expected the header 'type', 'height', 'width', 'map'", text[:40], len(header) + 1
        )
    if not header[0].startswith("type"):
        raise fail("expected 'type octile'", header[0], 1)
    dims: dict[str, int] = {}
    for i, word in ((1, "height"), (2, "width")):
        parts = header[i].split()
        if len(parts) != 2 or parts[0] != word or not parts[1].isdigit() or int(parts[1]) < 1:
            raise fail(f"expected '{word} N' with N >= 1", header[i], i + 1)
        dims[word] = int(parts[1])
    if header[3] != "map":
        raise fail("expected 'map'", header[3], 4)
    height, width = dims["height"], dims["width"]
    if height * width > MAX_CELLS:
        raise fail(f"expected at most {MAX_CELLS} cells", f"{width}x{height}", 2)
    rows = [ln.rstrip("\r\n") for ln in lines[4:]]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        raise fail(f"expected {height} rows after the header, found {len(rows)}", len(rows), 5)
    for y, row in enumerate(rows):
        if len(row) != width:
            raise fail(f"row {y} has {len(row)} characters, expected {width}", row[:40], y + 5)
        bad = set(row) - FREE_CHARS - BLOCKED_CHARS
        if bad:
            raise fail(f"row {y} has unknown characters {''.join(sorted(bad))!r}", row[:40], y + 5)
    return GridMap.from_rows(rows, name=name)


def read_map(path: str | Path) -> GridMap:
    """Read a MovingAI ``.map`` file.

    Parameters
    ----------
    path : str or Path
        The ``.map`` file.

    Returns
    -------
    GridMap
        Named after the file's stem.

    Raises
    ------
    ScenarioError
        If the file cannot be read (see :func:`dpcopt.readers.read_input_text`,
        key ``map.file``) or does not parse (:func:`parse_map`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = pathlib.Path(d, "tiny.map")
    ...     _ = p.write_text("type octile\\nheight 1\\nwidth 2\\nmap\\n.@\\n")
    ...     read_map(p)
    GridMap('tiny', 2x1, 1 blocked)
    """
    path = Path(path)
    return parse_map(read_input_text(path, key="map.file"), file=str(path), name=path.stem)


def parse_scen(text: str, *, file: str | None = None) -> list[ScenRow]:
    """Parse the text of a MovingAI ``.scen`` file.

    Parameters
    ----------
    text : str
        The whole file: a ``version`` line, then one agent per line of nine
        tab-separated fields (bucket, map, width, height, start x, start y,
        goal x, goal y, optimal length); lines split on any whitespace are
        accepted too, blank lines are skipped.
    file : str or None
        The file's path, named in error messages.

    Returns
    -------
    list of ScenRow
        In file order.

    Raises
    ------
    ScenarioError
        For a missing ``version`` line, or a line that is not nine fields with
        integer sizes and coordinates and a numeric length (key
        ``agents.scen``).

    Examples
    --------
    >>> rows = parse_scen("version 1\\n0\\tm.map\\t8\\t8\\t1\\t2\\t3\\t4\\t2.8\\n")
    >>> rows[0].start, rows[0].goal
    ((1, 2), (3, 4))
    """
    lines = text.splitlines()
    if not lines or not lines[0].strip().startswith("version"):
        raise ScenarioError(
            "line 1: expected 'version 1'",
            file=file,
            key="agents.scen",
            value=lines[0] if lines else "",
        )
    rows: list[ScenRow] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.split("\t")
        if len(f) != 9:
            f = line.split()
        try:
            if len(f) != 9:
                raise ValueError
            rows.append(
                ScenRow(
                    line=n,
                    map_name=f[1],
                    width=int(f[2]),
                    height=int(f[3]),
                    start=(int(f[4]), int(f[5])),
                    goal=(int(f[6]), int(f[7])),
                    optimal_length=float(f[8]),
                )
            )
        except ValueError:
            raise ScenarioError(
                f"line {n}: expected nine tab-separated fields",
                file=file,
                key="agents.scen",
                value=line,
            ) from None
    return rows


def read_scen(path: str | Path) -> list[ScenRow]:
    """Read a MovingAI ``.scen`` file.

    Parameters
    ----------
    path : str or Path
        The ``.scen`` file.

    Returns
    -------
    list of ScenRow

    Raises
    ------
    ScenarioError
        If the file cannot be read (key ``agents.scen``) or does not parse
        (:func:`parse_scen`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = pathlib.Path(d, "tiny.scen")
    ...     _ = p.write_text("version 1\\n0\\ttiny.map\\t2\\t1\\t0\\t0\\t1\\t0\\t1\\n")
    ...     [(r.line, r.start, r.goal, r.optimal_length) for r in read_scen(p)]
    [(2, (0, 0), (1, 0), 1.0)]
    """
    path = Path(path)
    return parse_scen(read_input_text(path, key="agents.scen"), file=str(path))
