"""The plotting convention's plumbing: new axes through pyplot, a holder of panels, saving.

Every public plot function is ``plot_x(obj, *, ax=None, **kw)``. With ``ax``
None it creates its figure through :mod:`matplotlib.pyplot`, so that Jupyter
shows it inline; nothing here picks a backend (only the CLI does, when it
writes files).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Panels", "new_axes", "new_figure", "panel_axes", "save_figure"]


def new_figure(*, figsize: tuple[float, float], layout: str | None = "constrained") -> Any:
    """A figure registered with pyplot (displayed inline by Jupyter)."""
    import matplotlib.pyplot as plt

    return plt.figure(figsize=figsize, layout=layout)


def new_axes(ax: Any, *, figsize: tuple[float, float] = (6.4, 6.4), **subplot_kw: Any) -> Any:
    """``ax`` itself, or the axes of a new pyplot figure."""
    if ax is not None:
        return ax
    return new_figure(figsize=figsize).add_subplot(**subplot_kw)


@dataclass(frozen=True, repr=False)
class Panels:
    """Several Axes of one figure, returned by plot functions that draw more than one.

    Index by position or by name (``panels["gain"]``), iterate, or use
    ``figure``.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, (a, b) = plt.subplots(1, 2)
    >>> p = Panels(fig, (a, b), ("left", "right"))
    >>> p["right"] is b, p[0] is a, len(p), p
    (True, True, 2, Panels('left', 'right'))
    >>> plt.close(fig)
    """

    figure: Any
    axes: tuple[Any, ...]
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "axes", tuple(self.axes))
        object.__setattr__(self, "names", tuple(self.names))
        if len(self.axes) != len(self.names):
            raise ValueError(f"{len(self.axes)} axes but {len(self.names)} names")

    def __getitem__(self, key: int | str) -> Any:
        if isinstance(key, str):
            if key not in self.names:
                raise KeyError(f"no panel {key!r} (panels: {', '.join(self.names)})")
            return self.axes[self.names.index(key)]
        return self.axes[key]

    def __iter__(self) -> Iterator[Any]:
        return iter(self.axes)

    def __len__(self) -> int:
        return len(self.axes)

    def __repr__(self) -> str:
        return f"Panels({', '.join(repr(n) for n in self.names)})"


def panel_axes(
    ax: Any, names: Sequence[str], make: Any, *, what: str
) -> tuple[Any, tuple[Any, ...]]:
    """``(figure, axes)``: the caller's ``len(names)`` axes, or ``make()``'s new ones.

    ``ax`` may be a sequence, a :class:`Panels`, or the numpy array of Axes that
    ``plt.subplots(rows, cols)`` returns (flattened in row-major order).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, grid = plt.subplots(2, 2)
    >>> f, axes = panel_axes(grid, "abcd", None, what="demo")
    >>> f is fig, axes == tuple(grid.flat)
    (True, True)
    >>> plt.close(fig)
    """
    if ax is None:
        fig, axes = make()
        return fig, tuple(axes)
    if isinstance(ax, (Sequence, Panels)):
        axes = tuple(ax)
    elif isinstance(ax, np.ndarray):
        axes = tuple(ax.flat)
    else:
        axes = (ax,)
    if len(axes) != len(names):
        raise ValueError(f"{what} draws {len(names)} panels ({', '.join(names)}): got {len(axes)}")
    return axes[0].figure, axes


def _version() -> str:
    # from the installed metadata: importing the dpcopt package would import the front door
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dpcopt")
    except PackageNotFoundError:
        return "unknown"


def save_figure(obj: Any, path: str | Path, *, dpi: int = 120) -> Path:
    """Save the figure of an Axes, a :class:`Panels` or a Figure; the format follows the suffix.

    Examples
    --------
    >>> import os, tempfile
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> save_figure(ax, os.path.join(tempfile.mkdtemp(), "a.png")).suffix
    '.png'
    >>> plt.close(fig)
    """
    fig = getattr(obj, "figure", obj)
    meta = {"Software": f"dpcopt {_version()}"} if str(path).lower().endswith(".png") else None
    fig.savefig(path, dpi=dpi, metadata=meta)
    return Path(path)
