"""Where the CLI writes: never over a file the user already has.

Every output path a command takes (``--out``, ``--plot``, ``--animate``...)
goes through :func:`check_output` before any work starts, so a typo cannot
replace a scenario, a plan or a figure the user wrote; ``--force`` is the
explicit way to replace an earlier output.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from dpcopt.errors import InputError

__all__ = ["check_output"]


def check_output(
    path: str | Path | None,
    *,
    option: str,
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
) -> Path | None:
    """Check that ``path`` may be written; return it as a :class:`Path`.

    Raises :class:`~dpcopt.errors.InputError` (exit 2) when the path is one of
    the command's ``inputs`` (even with ``force``), when it exists and
    ``force`` is false, or when its folder does not exist.

    Examples
    --------
    >>> check_output(None, option="--out") is None
    True
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp(); p = os.path.join(d, "plan.json")
    >>> check_output(p, option="--out").name
    'plan.json'
    >>> _ = open(p, "w").write("{}")
    >>> check_output(p, option="--out")
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: --out: the file exists; not overwriting it (pass --force to replace it) (got '...plan.json')
    """
    if path is None:
        return None
    out = Path(path)
    for given in inputs:
        if given is not None and Path(given).exists() and out.exists() and out.samefile(given):
            raise InputError(
                "is an input of this command; not overwriting it", key=option, value=str(path)
            )
    if out.is_dir():
        raise InputError("is a folder, expected a file name", key=option, value=str(path))
    if out.exists() and not force:
        raise InputError(
            "the file exists; not overwriting it (pass --force to replace it)",
            key=option,
            value=str(path),
        )
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError("its folder does not exist", key=option, value=str(path))
    return out
