"""Figures of stability reports: the closed loops' eigenvalues, and the decay rate against the gain.

:func:`plot_stability` draws both panels (``report.plot()``);
:func:`plot_eigenvalues` and :func:`plot_gain_curve` draw one each. A report
is a :class:`~dpcopt.formation.stability.StabilityReport` (its pinned loop
too, when it has one), a switching report (every mode and the union graph)
or a sequence of ``(label, report)``. Reports are duck-typed: the formation
module imports this one back for ``.plot()``.

Examples
--------
>>> import numpy as np
>>> from dpcopt.formation import Topology, analyze
>>> r = analyze(Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1)), gamma=1.0,
...             pinning=[1, 0, 0, 0])
>>> p = r.plot()
>>> p, len(p["eigenvalues"].collections)
(Panels('eigenvalues', 'gain'), 2)
>>> import matplotlib.pyplot as plt; plt.close(p.figure)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dpcopt.formation.spectrum import max_real_curve
from dpcopt.plotting._figure import Panels, new_axes, new_figure, panel_axes

__all__ = ["plot_stability", "plot_eigenvalues", "plot_gain_curve"]

_MARKERS = "os^Dv<>p*h"


@dataclass(frozen=True)
class _Loop:
    """One closed loop of one report, as drawn."""

    label: str
    eigenvalues: np.ndarray
    mu: np.ndarray
    gamma: float
    beta: float
    max_real: float | None
    converges: bool  # structurally: a spanning tree (consensus), every agent reached (pinned)
    pinned: bool


def _labelled(reports: Any) -> list[tuple[str, Any]]:
    if hasattr(reports, "windows") and hasattr(reports, "union"):  # switching
        modes = [
            (f"[{t0:g}, {'end' if np.isinf(t1) else f'{t1:g}'}]", r)
            for t0, t1, r in reports.windows
        ]
        return [*modes, ("union", reports.union)]
    if hasattr(reports, "eigenvalues"):
        return [("", reports)]
    return [(str(label), r) for label, r in reports]


def _loops(reports: Any) -> list[_Loop]:
    out = []
    for label, r in _labelled(reports):
        tag = f"{label}: " if label else ""
        out.append(
            _Loop(
                f"{tag}consensus (L)" if r.pinned is not None else label,
                r.eigenvalues,
                r.mu,
                r.gamma,
                r.beta,
                r.max_real_nonzero,
                r.spanning_tree,
                False,
            )
        )
        p = r.pinned
        if p is not None:
            out.append(
                _Loop(
                    f"{tag}pinned (L + B)",
                    p.eigenvalues,
                    p.mu,
                    r.gamma,
                    r.beta,
                    p.max_real,
                    p.reached,
                    True,
                )
            )
    return out


def _thresholds(reports: Any) -> dict[str, float | None]:
    pairs = _labelled(reports)
    tree = [r for _, r in pairs if r.spanning_tree]
    out = {
        "paper (sqrt(2/-Re mu))": max((r.gamma_paper for r in tree), default=None),
        "exact (closed form)": max((r.gamma_exact for r in tree), default=None),
        "numeric (bisection)": max((r.gamma_numeric for r in tree), default=None),
    }
    pinned = [r.pinned for _, r in pairs if r.pinned is not None and r.pinned.reached]
    if pinned:
        # two loops on one axis: say which loop each threshold belongs to
        out = {f"consensus {name}": value for name, value in out.items()}
        out["pinned exact (L + B)"] = max(p.gamma_exact for p in pinned)
    return out


def plot_eigenvalues(reports: Any, *, ax: Any = None) -> Any:
    """Each loop's eigenvalues (Gamma's) in the complex plane, at the report's gain.

    Parameters
    ----------
    reports : StabilityReport, SwitchingStabilityReport or sequence of (label, report)
        What to draw: one scatter per loop (consensus, and pinned when the
        report has one) of each report.
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot figure.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (``Re sigma`` against ``Im sigma``).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.formation import Topology, analyze
    >>> r = analyze(Topology.complete(("a", "b", "c")), gamma=1.0, pinning=[1, 0, 0])
    >>> ax = plot_eigenvalues([("complete", r)])
    >>> len(ax.collections), ax.get_xlabel()
    (2, 'Re sigma')
    >>> plt.close(ax.figure)
    """
    ax = new_axes(ax, figsize=(5.5, 4.6))
    for i, loop in enumerate(_loops(reports)):
        eig = loop.eigenvalues
        tag = f"{loop.label}, " if loop.label else ""
        ax.scatter(
            eig.real,
            eig.imag,
            marker=_MARKERS[i % len(_MARKERS)],
            s=22,
            alpha=0.75,
            label=f"{tag}gamma={loop.gamma:g}",
        )
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.8", lw=0.6)
    ax.set_xlabel("Re sigma")
    ax.set_ylabel("Im sigma")
    ax.set_title("eigenvalues of Gamma")
    ax.legend(fontsize=8, loc="best")
    return ax


def plot_gain_curve(reports: Any, *, ax: Any = None, points: int = 400) -> Any:
    """Largest non-structural real part against the gain, per loop, with the thresholds marked.

    A loop that can never converge (no spanning tree; an agent that hears no
    pinned agent) is drawn dashed.

    Parameters
    ----------
    reports : StabilityReport, SwitchingStabilityReport or sequence of (label, report)
        What to draw; the thresholds marked are the largest over the reports.
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot figure.
    points : int, default 400
        Gains on the curve, evenly spaced from 0 to 1.6 times the largest
        threshold or gain.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.formation import Topology, analyze
    >>> r = analyze(Topology.complete(("a", "b", "c")), gamma=1.0, pinning=[1, 0, 0])
    >>> ax = plot_gain_curve(r, points=10)
    >>> len(ax.lines[0].get_xdata())
    10
    >>> plt.close(ax.figure)
    """
    ax = new_axes(ax, figsize=(5.5, 4.6))
    loops = _loops(reports)
    thresholds = _thresholds(reports)
    finite = [v for v in thresholds.values() if v is not None]
    top = 1.6 * max([*finite, *(loop.gamma for loop in loops), 1e-3])
    grid = np.linspace(0.0, top, points)
    for i, loop in enumerate(loops):
        curve = max_real_curve(loop.mu, grid, beta=loop.beta)
        name = loop.label or "max Re"
        # structural zeros left over rule out convergence at any gain
        style = "-" if loop.converges else "--"
        if not loop.converges:
            name += " (never converges: " + (
                "an agent hears no pinned agent)" if loop.pinned else "no spanning tree)"
            )
        (line,) = ax.plot(grid, curve, style, label=name)
        if loop.max_real is not None:
            marker = _MARKERS[i % len(_MARKERS)]
            ax.plot([loop.gamma], [loop.max_real], marker=marker, color=line.get_color())
    ax.axhline(0.0, color="0.3", lw=0.8)
    styles = ("--", "-", ":", "-.")
    for (name, value), style in zip(thresholds.items(), styles, strict=False):
        if value is not None:
            ax.axvline(value, ls=style, color="k", lw=1.1, label=f"{name} = {value:.4g}")
    ax.set_xlabel("gamma")
    ax.set_ylabel("largest nonzero Re sigma")
    beta = loops[0].beta if loops else 0.0
    ax.set_title(f"decay rate against the gain (beta = {beta:g})")
    ax.legend(fontsize=8, loc="best")
    return ax


def plot_stability(reports: Any, *, ax: Any = None, points: int = 400) -> Panels:
    """Two panels: :func:`plot_eigenvalues` and :func:`plot_gain_curve`.

    Parameters
    ----------
    reports : StabilityReport, SwitchingStabilityReport or sequence of (label, report)
        Several reports (the modes of a switching topology) share the axes;
        the thresholds marked are the largest over them.
    ax : two matplotlib Axes, optional
        None: a new pyplot figure.
    points : int, default 400
        Gains on the curve.

    Returns
    -------
    Panels
        Named ``eigenvalues`` and ``gain``.

    Raises
    ------
    ValueError
        An empty sequence of reports, or ``ax`` that is not two axes.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from dpcopt.formation import Topology, analyze
    >>> r = analyze(Topology.complete(("a", "b", "c")), gamma=1.0, pinning=[1, 0, 0])
    >>> fig, axes = plt.subplots(1, 2)
    >>> plot_stability(r, ax=list(axes), points=10)["gain"] is axes[1]
    True
    >>> plt.close(fig)
    """
    names = ("eigenvalues", "gain")

    def make() -> tuple[Any, Any]:
        fig = new_figure(figsize=(11, 4.6))
        return fig, fig.subplots(1, 2)

    if isinstance(reports, Sequence) and not reports:
        raise ValueError("no report to plot")
    fig, axes = panel_axes(ax, names, make, what="plot_stability")
    plot_eigenvalues(reports, ax=axes[0])
    plot_gain_curve(reports, ax=axes[1], points=points)
    return Panels(fig, axes, names)
