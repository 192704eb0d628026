"""The results table: one Parquet file per finished task in ``DIR/results/``.

``pandas.read_parquet("DIR/results")`` reads them all as one table (SUITE.md
columns, plus ``task``, the task key that makes a rerun skip finished tasks, and
``cpu_time``, the CPU seconds of the task's process: on a shared machine, wall
time measures the load, CPU time the work).
Each row is written to a hidden temporary name and renamed into place, so a
crash leaves either the whole row or nothing; pyarrow ignores names starting
with ``.`` when it reads the folder.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["SCHEMA", "COLUMNS", "write_row", "done_keys", "read_results"]

SCHEMA = pa.schema(
    [
        ("suite", pa.string()),
        ("scenario", pa.string()),
        ("map", pa.string()),
        ("agents", pa.int64()),
        ("method", pa.string()),
        ("options", pa.string()),
        ("seed", pa.int64()),
        ("status", pa.string()),
        ("cost", pa.float64()),
        ("lower_bound", pa.float64()),
        ("gap", pa.float64()),
        ("solve_time", pa.float64()),
        ("wall_time", pa.float64()),
        ("peak_memory_mb", pa.float64()),
        ("cpu_time", pa.float64()),
        ("horizon", pa.int64()),
        ("valid", pa.bool_()),
        ("paths", pa.string()),
        ("message", pa.string()),
        ("worker", pa.string()),
        ("dpcopt_version", pa.string()),
        ("started_at", pa.string()),
        ("task", pa.string()),
    ]
)
COLUMNS = tuple(SCHEMA.names)


def write_row(results_dir: str | Path, row: dict[str, Any]) -> Path:
    """Write one task's row atomically as ``results_dir/<task>.parquet``.

    Parameters
    ----------
    results_dir : path
        The ``results`` folder of a sweep (created if missing).
    row : dict
        A value for every column of :data:`COLUMNS` (extra keys are ignored);
        ``row["task"]`` names the file.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        ``row`` lacks a column.

    Examples
    --------
    >>> import tempfile
    >>> tmp = tempfile.mkdtemp()
    >>> row = dict.fromkeys(COLUMNS)
    >>> row.update(task="k1", method="dpc", status="optimal", cost=4.0)
    >>> write_row(tmp, row).name
    'k1.parquet'
    >>> done_keys(tmp)
    {'k1'}
    >>> write_row(tmp, {"task": "k2"})
    Traceback (most recent call last):
    ...
    ValueError: row without columns [...]
    """
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    missing = set(COLUMNS) - set(row)
    if missing:
        raise ValueError(f"row without columns {sorted(missing)}")
    table = pa.Table.from_pylist([{k: row[k] for k in COLUMNS}], schema=SCHEMA)
    final = results_dir / f"{row['task']}.parquet"
    tmp = results_dir / f".{row['task']}.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, final)
    return final


def done_keys(results_dir: str | Path) -> set[str]:
    """The task keys that already have a row.

    Parameters
    ----------
    results_dir : path
        The ``results`` folder of a sweep; it need not exist.

    Returns
    -------
    set of str
        The stems of its ``*.parquet`` files (empty when the folder is missing).

    Examples
    --------
    >>> import tempfile
    >>> done_keys(tempfile.mkdtemp()), done_keys("/nonexistent/results")
    (set(), set())
    """
    d = Path(results_dir)
    if not d.is_dir():
        return set()
    return {p.stem for p in d.glob("*.parquet")}


def read_results(out_dir: str | Path):
    """The whole table as a :class:`pandas.DataFrame` (SUITE.md columns, one row per task).

    Parameters
    ----------
    out_dir : path
        The sweep's folder (its ``results`` subfolder is read) or the
        ``results`` folder itself.

    Returns
    -------
    pandas.DataFrame
        One row per task with the columns of :data:`COLUMNS`; an empty table
        with those columns when there is no row yet.

    Examples
    --------
    >>> import tempfile
    >>> sweep = tempfile.mkdtemp()
    >>> read_results(sweep).empty
    True
    >>> row = dict.fromkeys(COLUMNS)
    >>> row.update(task="k1", method="dpc", status="optimal", cost=4.0)
    >>> _ = write_row(f"{sweep}/results", row)
    >>> df = read_results(sweep)
    >>> len(df), df["method"].tolist(), df["cost"].tolist()
    (1, ['dpc'], [4.0])
    """
    import pandas as pd

    d = Path(out_dir)
    d = d / "results" if (d / "results").is_dir() else d
    if not any(d.glob("*.parquet")):
        return pd.DataFrame(
            {c: pd.Series(dtype=SCHEMA.field(c).type.to_pandas_dtype()) for c in COLUMNS}
        )
    return pd.read_parquet(d)
