"""The ``dpcopt`` command line: parse, run, print; exit codes from SCENARIO.md.

Each subcommand lives in its own module of this package with two functions,
``add_parser(subparsers)`` and ``run(args) -> int``. Bad input anywhere below
raises :class:`dpcopt.errors.InputError`; :func:`main` turns it into one line
on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from dpcopt.errors import InputError

__all__ = ["main", "COMMANDS"]

# command name -> module in this package
COMMANDS = {
    "solve": "solve_cmd",
    "validate": "validate_cmd",
    "show": "show_cmd",
    "compare": "compare_cmd",
    "simulate": "simulate_cmd",
    "stability": "stability_cmd",
    "bound": "bound_cmd",
    "bench": "bench_cmd",
    "report": "report_cmd",
    "generate": "generate_cmd",
}


class _Parser(argparse.ArgumentParser):
    """argparse exits 2 on usage errors already; keep its message to one line."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {' '.join(message.split())}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="dpcopt",
        description="Plan and control teams of vehicles that must stay in communication range "
        "and a safe distance apart. Exit codes: 0 success, 1 no valid plan (or an invalid one), "
        "2 bad input.",
    )
    from dpcopt import __version__

    parser.add_argument("--version", action="version", version=f"dpcopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in COMMANDS.values():
        mod = importlib.import_module(f"dpcopt.cli.{module}")
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``dpcopt`` command and return its exit code.

    Parameters
    ----------
    argv : sequence of str or None
        The arguments after ``dpcopt`` (``["solve", "s.yaml"]``); ``None``
        reads ``sys.argv[1:]``.

    Returns
    -------
    int
        The command's own code (0 success, 1 no valid plan or an invalid one);
        2 for bad input (an :class:`~dpcopt.errors.InputError`, or running out
        of memory), written to stderr as one line; 0 when stdout is closed
        early (a broken pipe); 130 when interrupted.

    Raises
    ------
    SystemExit
        From argparse: code 2 for a usage error (one line on stderr), 0 for
        ``--help`` and ``--version``.

    Examples
    --------
    >>> main(["validate", "no-such-scenario.yaml", "no-such-plan.json"])
    2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except InputError as exc:
        sys.stderr.write(f"dpcopt {args.command}: {exc}\n")
        return 2
    except MemoryError:  # the estimate of dpcopt.memory let through more than fits
        sys.stderr.write(
            f"dpcopt {args.command}: out of memory; lower --memory-limit (GB) so that such a"
            " solve is refused up front, or use a smaller map, horizon or team\n"
        )
        return 2
    except BrokenPipeError:  # `dpcopt solve ... | head`
        return 0
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
