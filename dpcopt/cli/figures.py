"""Figures and animations written by the CLI: the one place that selects a matplotlib backend.

The library never calls :func:`matplotlib.use` (a notebook keeps its inline
backend); the CLI only writes files, so it selects Agg, once, before the
first figure, when an output file was asked for.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dpcopt.outputs import write_output

__all__ = ["use_file_backend", "save_plot", "write_animation"]


def use_file_backend() -> None:
    """Select matplotlib's Agg backend: files only, no window, no display needed."""
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg")


def save_plot(path: Path | None, draw: Callable[[], Any], *, option: str) -> None:
    """Unless ``path`` is None: ``draw()`` (an Axes, Panels or Figure), save it there, close it."""
    if path is None:
        return
    use_file_backend()
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from dpcopt.plotting import save_figure

    drawn = draw()
    fig = drawn if isinstance(drawn, Figure) else drawn.figure
    try:
        write_output(path, lambda p: save_figure(fig, p), option=option)
    finally:
        plt.close(fig)


def write_animation(
    path: Path | None, animate: Callable[..., Any], *, option: str, quiet: bool
) -> None:
    """Unless ``path`` is None: ``animate(path, progress=...)``, then "wrote FILE" on stderr.

    The progress bar and the line are left out with ``--quiet``.
    """
    if path is None:
        return
    # the GIF writers draw on their own Agg canvas: no backend to select
    write_output(path, lambda p: animate(p, progress=not quiet), option=option)
    if not quiet:
        sys.stderr.write(f"wrote {path}\n")
