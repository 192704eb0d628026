"""Where the CLI writes: never over a file the user already has.

Every output path a command takes (``--out``, ``--plot``, ``--animate``...)
goes through :func:`check_output` before any work starts, so a typo cannot
replace a scenario, a plan or a figure the user wrote; ``--force`` is the
explicit way to replace an earlier output.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

from dpcopt.errors import InputError

__all__ = [
    "check_output",
    "check_outputs",
    "writing",
    "write_output",
    "PLOT_SUFFIXES",
    "ANIMATION_SUFFIXES",
    "JSON_SUFFIXES",
]

# What matplotlib writes without extra software; checked before any work starts.
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
ANIMATION_SUFFIXES = (".gif",)
JSON_SUFFIXES = (".json",)


def check_output(
    path: str | Path | None,
    *,
    option: str,
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
    suffixes: Iterable[str] | None = None,
) -> Path | None:
    """Check that ``path`` may be written; return it as a :class:`Path`.

    Parameters
    ----------
    path : str or Path or None
        Where the command would write; ``None`` (no such output) passes.
    option : str
        The command-line option that named it (for the error message).
    inputs : iterable of paths
        The command's input files, never overwritten, even with ``force``.
    force : bool
        Allow replacing an existing file.
    suffixes : iterable of str, optional
        Allowed suffixes, e.g. ``(".png", ".pdf")`` (a plot named ``mine`` would be
        saved as ``mine.png``, past this check: so a suffix is required).

    Returns
    -------
    Path or None

    Raises
    ------
    InputError
        When the path is an input, exists without ``force``, is a folder, lies in a
        folder that does not exist, or has a suffix not in ``suffixes`` (exit 2).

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
    if suffixes is not None:
        allowed = tuple(suffixes)
        if out.suffix.lower() not in allowed:
            raise InputError(
                f"expected a file name ending in {', '.join(allowed)}", key=option, value=str(path)
            )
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


def check_outputs(
    paths: Mapping[str, str | Path | None],
    *,
    inputs: Iterable[str | Path | None] = (),
    force: bool = False,
    suffixes: Mapping[str, Iterable[str]] | None = None,
) -> dict[str, Path | None]:
    """:func:`check_output` for each option, and no two options naming one file.

    Parameters
    ----------
    paths : mapping
        ``{option: path or None}``.
    inputs, force
        As in :func:`check_output`.
    suffixes : mapping, optional
        ``{option: allowed suffixes}``.

    Returns
    -------
    dict
        ``{option: Path or None}``.

    Raises
    ------
    InputError
        As :func:`check_output`, or when two options name the same file.

    Examples
    --------
    >>> check_outputs({"--out": None, "--plot": None})
    {'--out': None, '--plot': None}
    """
    inputs = list(inputs)
    checked = {
        option: check_output(
            p, option=option, inputs=inputs, force=force, suffixes=(suffixes or {}).get(option)
        )
        for option, p in paths.items()
    }
    seen: dict[Path, str] = {}
    for option, p in checked.items():
        if p is None:
            continue
        key = p.resolve()
        if key in seen:
            raise InputError(f"names the same file as {seen[key]}", key=option, value=str(p))
        seen[key] = option
    return checked


@contextmanager
def writing(path: Path, *, option: str) -> Iterator[Path]:
    """Write ``path`` inside this block; an OS error becomes an :class:`InputError`.

    Parameters
    ----------
    path : Path
    option : str
        The option that named the file (for the error message).

    Yields
    ------
    Path
        ``path`` itself.

    Examples
    --------
    >>> from pathlib import Path
    >>> with writing(Path("/no/such/folder/x.json"), option="--out") as p:
    ...     p.write_text("{}")
    Traceback (most recent call last):
    ...
    dpcopt.errors.InputError: --out: cannot write the file (No such file or directory) (got '/no/such/folder/x.json')
    """
    try:
        yield path
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        raise InputError(f"cannot write the file ({reason})", key=option, value=str(path)) from None


def write_output(path: Path | None, write: Callable[[Path], object], *, option: str) -> None:
    """Call ``write(path)`` unless ``path`` is None, reporting OS errors as bad input.

    Parameters
    ----------
    path : Path or None
    write : callable
        ``write(path)`` writes the file.
    option : str
        The option that named the file.

    Examples
    --------
    >>> write_output(None, print, option="--out")  # nothing asked for, nothing written
    """
    if path is None:
        return
    with writing(path, option=option):
        write(path)
