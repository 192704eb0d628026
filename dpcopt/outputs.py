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

    Raises :class:`~dpcopt.errors.InputError` (exit 2) when the path is one of
    the command's ``inputs`` (even with ``force``), when it exists and
    ``force`` is false, when its folder does not exist, or when its suffix is
    not one of ``suffixes`` (a plot named ``mine`` would be saved as
    ``mine.png``, past this check: so a suffix is required).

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
    """:func:`check_output` for each option, and no two options naming one file."""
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
    """Write ``path`` inside this block; an OS error becomes an :class:`InputError`."""
    try:
        yield path
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        raise InputError(f"cannot write the file ({reason})", key=option, value=str(path)) from None


def write_output(path: Path | None, write: Callable[[Path], object], *, option: str) -> None:
    """Call ``write(path)`` unless ``path`` is None, reporting OS errors as bad input."""
    if path is None:
        return
    with writing(path, option=option):
        write(path)
