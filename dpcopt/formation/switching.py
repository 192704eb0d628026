"""Stability of a switching topology: every mode and the union graph, at one gain.

Examples
--------
>>> from dpcopt.formation.topology import SwitchingTopology, Topology
>>> names = ("a", "b")
>>> s = SwitchingTopology(names, ((0, 4, Topology(names, [[0, 1], [0, 0]])),
...                               (5, 9, Topology(names, [[0, 0], [1, 0]]))))
>>> analyze_switching(s, gamma=1.0).stable
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from dpcopt.formation.spectrum import NumericMethod
from dpcopt.formation.stability import StabilityReport, analyze, default_gain
from dpcopt.formation.topology import SwitchingTopology

__all__ = ["SwitchingStabilityReport", "analyze_switching", "SWITCHING_NOTE"]

SWITCHING_NOTE = (
    "Per-mode checks are necessary, not sufficient: under arbitrary switching the team may stay"
    " in any mode, so every mode must be stable, but switching among stable modes can still"
    " diverge (and switching through modes without spanning trees can converge when their"
    " union has one)."
)


def _max_or_none(values: list[float | None]) -> float | None:
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


@dataclass(frozen=True)
class SwitchingStabilityReport:
    """Each mode of a switching topology and its union graph, at one common gain.

    ``stable`` is True when every mode is stable: necessary for stability
    under arbitrary switching, not sufficient (:data:`SWITCHING_NOTE`).

    Attributes
    ----------
    windows : tuple of (float, float, StabilityReport)
        ``(from, to, report)`` per mode, in schedule order (``to`` may be ``inf``).
    union : StabilityReport
        The report of the union graph at the same gain.
    note : str, default SWITCHING_NOTE
        What the per-mode verdict does and does not prove.

    Examples
    --------
    >>> from dpcopt.formation.topology import SwitchingTopology, Topology
    >>> names = ("a", "b")
    >>> s = SwitchingTopology(names, ((0, 4, Topology(names, [[0, 1], [0, 0]])),
    ...                               (5, 9, Topology(names, [[0, 0], [1, 0]]))))
    >>> r = analyze_switching(s, gamma=1.0)
    >>> len(r.modes), r.spanning_tree, r.gamma_exact, r.pinned_gamma_exact
    (2, True, 0.0, None)
    """

    windows: tuple[tuple[float, float, StabilityReport], ...]
    union: StabilityReport
    note: str = SWITCHING_NOTE

    @property
    def modes(self) -> tuple[StabilityReport, ...]:
        return tuple(w[2] for w in self.windows)

    @property
    def stable(self) -> bool:
        return all(m.stable for m in self.modes)

    @property
    def spanning_tree(self) -> bool:
        return all(m.spanning_tree for m in self.modes)

    @property
    def gamma_exact(self) -> float | None:
        """The largest exact threshold over the modes (None if a mode has no spanning tree)."""
        return _max_or_none([m.gamma_exact for m in self.modes])

    @property
    def pinned_gamma_exact(self) -> float | None:
        """The pinned loop's largest exact threshold over the modes (None: unpinned or unreached)."""
        if any(m.pinned is None for m in self.modes):
            return None
        return _max_or_none([m.pinned.gamma_exact for m in self.modes])  # type: ignore[union-attr]

    def plot(self, *, ax: Any = None, **kw: Any) -> Any:
        """:func:`dpcopt.plotting.plot_stability` of every mode and the union graph.

        Parameters
        ----------
        ax : sequence of two matplotlib.axes.Axes, optional
            Where to draw; None: a new pyplot figure.
        **kw
            Passed on to :func:`~dpcopt.plotting.plot_stability` (``points``).

        Returns
        -------
        dpcopt.plotting.Panels
            The panels ``eigenvalues`` and ``gain``.

        Examples
        --------
        >>> import matplotlib.pyplot as plt
        >>> from dpcopt.formation.topology import SwitchingTopology, Topology
        >>> names = ("a", "b")
        >>> s = SwitchingTopology(names, ((0, 4, Topology(names, [[0, 1], [0, 0]])),
        ...                               (5, 9, Topology(names, [[0, 0], [1, 0]]))))
        >>> panels = analyze_switching(s, gamma=1.0).plot(points=20)
        >>> plt.close(panels.figure)
        """
        from dpcopt.plotting.formation import plot_stability

        return plot_stability(self, ax=ax, **kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; the thresholds are maxima over the modes, the eigenvalues per mode.

        Returns
        -------
        dict of str to Any
            ``switching`` (True), ``note``, the first mode's ``gamma`` and
            ``beta``, the thresholds as maxima over the modes (None if some
            mode has none), ``modes`` (each mode's
            :meth:`~dpcopt.formation.stability.StabilityReport.to_dict` with
            ``from`` / ``to``, ``to`` None for "until the end"), ``union``, and
            a ``pinned`` summary (or None).

        Examples
        --------
        >>> from dpcopt.formation.topology import SwitchingTopology, Topology
        >>> names = ("a", "b")
        >>> s = SwitchingTopology(names, ((0, 4, Topology(names, [[0, 1], [0, 0]])),
        ...                               (5, 9, Topology(names, [[0, 0], [1, 0]]))))
        >>> d = analyze_switching(s, gamma=1.0).to_dict()
        >>> d["switching"], [(m["from"], m["to"]) for m in d["modes"]], d["stable"]
        (True, [(0, 4), (5, 9)], True)
        """
        first = self.modes[0]
        reals = [m.max_real_nonzero for m in self.modes if m.max_real_nonzero is not None]
        return {
            "switching": True,
            "note": self.note,
            "gamma": first.gamma,
            "gamma_given": first.gamma_given,
            "beta": first.beta,
            "gamma_paper": _max_or_none([m.gamma_paper for m in self.modes]),
            "gamma_exact": self.gamma_exact,
            "gamma_numeric": _max_or_none([m.gamma_numeric for m in self.modes]),
            "spanning_tree": self.spanning_tree,
            "stable": self.stable,
            "max_real_nonzero": max(reals) if reals else None,
            "modes": [
                {"from": _time(t0), "to": _time(t1), **m.to_dict()} for t0, t1, m in self.windows
            ],
            "union": self.union.to_dict(),
            "pinned": None if first.pinned is None else _pinned_summary(self.modes),
        }


def _pinned_summary(modes: tuple[StabilityReport, ...]) -> dict[str, Any]:
    pinned = [m.pinned for m in modes]
    return {
        "loop": "L + B",
        "pinning": pinned[0].pinning.tolist(),  # type: ignore[union-attr]
        "gamma_exact": _max_or_none([p.gamma_exact for p in pinned]),  # type: ignore[union-attr]
        "gamma_numeric": _max_or_none([p.gamma_numeric for p in pinned]),  # type: ignore[union-attr]
        "stable": all(p.stable for p in pinned),  # type: ignore[union-attr]
    }


def _time(t: float) -> float | int | None:
    if math.isinf(t):
        return None  # JSON has no infinity: "until the end"
    return int(t) if float(t).is_integer() else t


def analyze_switching(
    switching: SwitchingTopology,
    *,
    gamma: float | None = None,
    beta: float = 0.0,
    pinning: Any = None,
    numeric: NumericMethod = "auto",
) -> SwitchingStabilityReport:
    """:func:`analyze` for every mode and for the union graph, at one gain.

    Without ``gamma`` every mode is evaluated at :func:`default_gain` of the
    largest exact threshold over the modes (and loops, with ``pinning``).

    Parameters
    ----------
    switching : SwitchingTopology
        The schedule of modes.
    gamma : float or None, default None
        The common gain; None: chosen as above (``gamma_given`` False in
        every report).
    beta : float, default 0.0
        The damping, as in :func:`~dpcopt.formation.stability.analyze`.
    pinning : array_like or None, default None
        ``K`` pinning gains: each report then describes the pinned loop too.
    numeric : {"auto", "gamma-matrix", "sigma-formula"}, default "auto"
        Method of ``gamma_numeric``.

    Returns
    -------
    SwitchingStabilityReport
        One report per window and one for the union graph.

    Raises
    ------
    TypeError
        When ``switching`` is not a :class:`SwitchingTopology`.
    InputError
        A bad gain, damping or pinning (from :func:`analyze`).

    Examples
    --------
    >>> from dpcopt.formation.topology import SwitchingTopology, Topology
    >>> names = ("a", "b")
    >>> s = SwitchingTopology(names, ((0, 4, Topology(names, [[0, 1], [0, 0]])),
    ...                               (5, 9, Topology(names, [[0, 0], [1, 0]]))))
    >>> r = analyze_switching(s, gamma=1.0)
    >>> [m.stable for m in r.modes], r.union.stable, r.stable
    ([True, True], True, True)
    """
    if not isinstance(switching, SwitchingTopology):
        raise TypeError(f"expected a SwitchingTopology, got {type(switching).__name__}")
    if gamma is None:
        first = [
            analyze(t, beta=beta, pinning=pinning, numeric=numeric) for t in switching.topologies
        ]
        gamma = default_gain(
            _max_or_none([m.gamma_exact for m in first]),
            *(m.pinned.gamma_exact for m in first if m.pinned is not None),
        )
        given = False
    else:
        given = True
    windows = []
    for t0, t1, topo in switching.windows:
        report = analyze(topo, gamma=gamma, beta=beta, pinning=pinning, numeric=numeric)
        if not given:
            report = _as_default(report)
        windows.append((t0, t1, report))
    union = analyze(switching.union(), gamma=gamma, beta=beta, pinning=pinning, numeric=numeric)
    return SwitchingStabilityReport(tuple(windows), union if given else _as_default(union))


def _as_default(report: StabilityReport) -> StabilityReport:
    return replace(report, gamma_given=False)
