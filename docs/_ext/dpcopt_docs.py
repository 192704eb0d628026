"""Sphinx extension: run ``dpcopt`` commands at build time and show their real output.

``{dpcopt-run} solve examples/scenarios/crossing-8x8.yaml`` in a MyST page runs
the command in-process from the repository root (so paths read as a user types
them) and renders the command line and what it printed as a console block. The
docs therefore cannot drift from the code: a command that fails in a way the page
does not expect (``:exit:`` gives the expected exit code, default 0) fails the
build.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shlex
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive, directives

REPO = Path(__file__).resolve().parents[2]


class DpcoptRun(Directive):
    """``.. dpcopt-run:: ARGS`` with option ``:exit: N`` and ``:lines: N`` (keep the first N)."""

    has_content = False
    required_arguments = 1
    final_argument_whitespace = True
    option_spec = {"exit": directives.nonnegative_int, "lines": directives.positive_int}

    def run(self):
        from dpcopt.cli import main

        args = shlex.split(self.arguments[0])
        expected = self.options.get("exit", 0)
        out, err = io.StringIO(), io.StringIO()
        cwd = os.getcwd()
        os.chdir(REPO)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(args)
                except SystemExit as exc:  # argparse (--help, usage errors)
                    code = int(exc.code or 0)
        finally:
            os.chdir(cwd)
        if code != expected:
            raise self.error(
                f"`dpcopt {' '.join(args)}` exited {code}, the page expects {expected}: "
                f"{err.getvalue().strip() or out.getvalue().strip()}"
            )
        text = _readable(out.getvalue()) + err.getvalue()
        lines = text.rstrip("\n").splitlines()
        limit = self.options.get("lines")
        if limit is not None and len(lines) > limit:
            lines = lines[:limit] + ["..."]
        shown = f"$ dpcopt {' '.join(shlex.quote(a) for a in args)}\n" + "\n".join(lines)
        if expected:
            shown += f"\n$ echo $?\n{code}"
        block = nodes.literal_block(shown, shown)
        block["language"] = "console"
        return [block]


def _readable(text: str) -> str:
    """One JSON object per line becomes one key per line (values stay compact)."""
    try:
        data = json.loads(text)
    except ValueError:
        return text
    if not isinstance(data, dict):
        return text
    body = ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in data.items())
    return "{\n" + body + "\n}\n"


def setup(app):
    app.add_directive("dpcopt-run", DpcoptRun)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
