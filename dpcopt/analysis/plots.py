"""Figures for stability reports: Gamma's eigenvalues, and the decay rate against the gain.

The figure is built on matplotlib's object API (no pyplot, no global backend
change), so it can be saved from scripts, servers and tests alike.

Examples
--------
>>> from dpcopt.stability import analyze
>>> from dpcopt.topology import Topology
>>> fig = stability_figure([("4-cycle", analyze(Topology(tuple("abcd"),
...     [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0]]), gamma=1.0))])
>>> len(fig.axes)
2
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from dpcopt.analysis.spectrum import sigma_pairs

__all__ = ["max_real_curve", "stability_figure"]


def max_real_curve(mu: np.ndarray, gammas: np.ndarray, *, beta: float = 0.0) -> np.ndarray:
    """Largest real part of Gamma's non-structural eigenvalues at each gain in ``gammas``.

    ``mu`` are the eigenvalues of ``-L`` with the structural zeros exactly 0
    (as in :attr:`dpcopt.stability.StabilityReport.mu`). NaN where there is
    no such eigenvalue.

    Examples
    --------
    >>> max_real_curve(np.array([0, -2 + 0j]), np.array([0.0, 1.0])).tolist()
    [0.0, -1.0]
    """
    mu = np.asarray(mu, dtype=complex)
    nonzero = mu[mu != 0]
    num_zero = int(np.count_nonzero(mu == 0))
    out = np.full(len(gammas), np.nan)
    for i, g in enumerate(np.asarray(gammas, dtype=float)):
        values = sigma_pairs(nonzero, g, beta=beta).ravel().real
        if beta > 0 and num_zero:
            values = np.append(values, -beta)
        if values.size:
            out[i] = values.max()
    return out


def stability_figure(reports: Sequence[tuple[str, object]], *, points: int = 400) -> Figure:
    """Two panels: Gamma's eigenvalues at the report's gain; max nonzero Re against gamma.

    Parameters
    ----------
    reports : sequence of (label, StabilityReport)
        One per topology (several for the modes of a switching topology).
        The thresholds of the first report with a spanning tree are marked,
        with the largest over all reports when there are several.
    points : int
        Gains on the curve.
    """
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    ax_eig, ax_gain = fig.subplots(1, 2)
    markers = "os^Dv<>p*h"
    with_tree = [r for _, r in reports if r.spanning_tree]
    thresholds = {
        "paper (sqrt(2/-Re mu))": max((r.gamma_paper for r in with_tree), default=None),
        "exact (closed form)": max((r.gamma_exact for r in with_tree), default=None),
        "numeric (bisection)": max((r.gamma_numeric for r in with_tree), default=None),
    }
    finite = [v for v in thresholds.values() if v is not None]
    gains = [r.gamma for _, r in reports]
    top = 1.6 * max([*finite, *gains, 1e-3]) or 1.0
    grid = np.linspace(0.0, top, points)
    for i, (label, r) in enumerate(reports):
        eig = r.eigenvalues
        marker = markers[i % len(markers)]
        tag = f"{label}: " if label else ""
        ax_eig.scatter(
            eig.real, eig.imag, marker=marker, s=22, alpha=0.75, label=f"{tag}gamma={r.gamma:g}"
        )
        curve = max_real_curve(r.mu, grid, beta=r.beta)
        name = label or "max Re"
        # without a spanning tree the extra zero eigenvalues rule out consensus at any gain
        style = "-" if r.spanning_tree else "--"
        name += "" if r.spanning_tree else " (no spanning tree: never stable)"
        (line,) = ax_gain.plot(grid, curve, style, label=name)
        if r.max_real_nonzero is not None:
            ax_gain.plot([r.gamma], [r.max_real_nonzero], marker=marker, color=line.get_color())
    ax_eig.axvline(0.0, color="0.3", lw=0.8)
    ax_eig.axhline(0.0, color="0.8", lw=0.6)
    ax_eig.set_xlabel("Re sigma")
    ax_eig.set_ylabel("Im sigma")
    ax_eig.set_title("eigenvalues of Gamma")
    ax_eig.legend(fontsize=8, loc="best")
    ax_gain.axhline(0.0, color="0.3", lw=0.8)
    styles = ("--", "-", ":")
    for (name, value), style in zip(thresholds.items(), styles, strict=True):
        if value is not None:
            ax_gain.axvline(value, ls=style, color="k", lw=1.1, label=f"{name} = {value:.4g}")
    ax_gain.set_xlabel("gamma")
    ax_gain.set_ylabel("largest nonzero Re sigma")
    beta = reports[0][1].beta if reports else 0.0
    ax_gain.set_title(f"decay rate against the gain (beta = {beta:g})")
    ax_gain.legend(fontsize=8, loc="best")
    return fig
