"""Does a gain make the formation converge? The paper's threshold, the exact one, a numeric one.

The closed loop of the formation law (19), without the avoidance term, is
``Gamma = [[0, I], [-L, -gamma L - beta I]]``; the team reaches consensus iff
the topology has a directed spanning tree and every eigenvalue of Gamma other
than the structural zeros (two for ``beta = 0``, one for ``beta > 0``) has a
negative real part (PAPER_NOTES section 3). :func:`analyze` reports:

- ``gamma_paper``: the paper's zeta(mu), read as ``sqrt(2 / -Re mu)``, the
  largest over the complex eigenvalues ``mu`` of ``-L`` (0 when all are real).
  Sufficient, conservative by ``sqrt(2) / sin(theta)``, ``theta = atan(Im mu / -Re mu)``.
  For ``beta > 0`` it is still this ``beta = 0`` value, still sufficient
  (damping only helps).
- ``gamma_exact``: the exact threshold in closed form.
- ``gamma_numeric``: bisection on the eigenvalues of Gamma, without the closed form.

For ``beta = 0`` stability needs ``gamma > gamma_exact`` (strictly: at
``gamma = 0`` an undirected team oscillates forever). For ``beta > 0`` and
``gamma_exact = 0`` every ``gamma >= 0`` is stable. Without a spanning tree
no gain works: the thresholds are None and ``stable`` is False.

Examples
--------
>>> import numpy as np
>>> from dpcopt.topology import Topology
>>> cycle = Topology(("a", "b", "c", "d"), np.roll(np.eye(4), 1, axis=1))
>>> r = analyze(cycle, gamma=1.0)
>>> round(r.gamma_exact, 4), round(r.gamma_paper, 4), round(r.gamma_numeric, 4)
(0.7071, 1.4142, 0.7071)
>>> r.stable, analyze(cycle, gamma=0.5).stable
(True, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from dpcopt.analysis.spectrum import (
    LaplacianSpectrum,
    NumericMethod,
    check_gain,
    exact_threshold,
    hurwitz_stable,
    laplacian_spectrum,
    max_real_nonzero,
    numeric_threshold,
    paper_threshold,
    sigma_pairs,
)
from dpcopt.topology import SwitchingTopology, Topology

__all__ = [
    "StabilityReport",
    "SwitchingStabilityReport",
    "analyze",
    "analyze_switching",
    "default_gain",
    "closed_loop_eigenvalues",
    "SWITCHING_NOTE",
]

SWITCHING_NOTE = (
    "Per-mode checks are necessary, not sufficient: under arbitrary switching the team may stay"
    " in any mode, so every mode must be stable, but switching among stable modes can still"
    " diverge (and switching through modes without spanning trees can converge when their"
    " union has one)."
)


def _pairs(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def _readonly(values: np.ndarray) -> np.ndarray:
    values = np.array(values, dtype=complex)
    values.setflags(write=False)
    return values


@dataclass(frozen=True)
class StabilityReport:
    """The result of :func:`analyze` for one topology at one gain.

    Attributes
    ----------
    agents : tuple of str
    gamma : float
        The gain the eigenvalues and ``stable`` refer to.
    gamma_given : bool
        False when :func:`analyze` chose ``gamma`` (see :func:`default_gain`).
    beta : float
    gamma_paper, gamma_exact, gamma_numeric : float or None
        The three thresholds; None without a spanning tree.
    numeric_method : {"gamma-matrix", "sigma-formula"}
        How ``gamma_numeric`` was computed (see
        :func:`dpcopt.analysis.spectrum.numeric_threshold`).
    spanning_tree : bool
    roots : tuple of str
        The agents that can root a directed spanning tree.
    stable : bool
        Consensus at ``gamma``: a spanning tree and the complex Hurwitz test
        for every nonzero ``mu``.
    max_real_nonzero : float or None
        The largest real part of Gamma's eigenvalues other than the
        structural zeros (None for a single agent with ``beta = 0``).
    eigenvalues : ndarray of complex, shape (2K,)
        Gamma's eigenvalues at ``gamma``, from the per-mu formula, sorted by
        decreasing real part.
    mu : ndarray of complex, shape (K,)
        The eigenvalues of ``-L`` (zeros exact), sorted by decreasing real part.
    """

    agents: tuple[str, ...]
    gamma: float
    gamma_given: bool
    beta: float
    gamma_paper: float | None
    gamma_exact: float | None
    gamma_numeric: float | None
    numeric_method: str
    spanning_tree: bool
    roots: tuple[str, ...]
    stable: bool
    max_real_nonzero: float | None
    eigenvalues: np.ndarray
    mu: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "eigenvalues", _readonly(self.eigenvalues))
        object.__setattr__(self, "mu", _readonly(self.mu))
        if self.eigenvalues.shape != (2 * len(self.agents),):
            raise ValueError(
                f"expected {2 * len(self.agents)} eigenvalues, got {self.eigenvalues.shape}"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the keys of ``dpcopt stability --json``.

        Examples
        --------
        >>> from dpcopt.topology import Topology
        >>> d = analyze(Topology.complete(("a", "b")), gamma=1.0).to_dict()
        >>> d["gamma_exact"], d["stable"], d["eigenvalues"][:2]
        (0.0, True, [[0.0, 0.0], [0.0, 0.0]])
        """
        return {
            "switching": False,
            "gamma": self.gamma,
            "gamma_given": self.gamma_given,
            "beta": self.beta,
            "gamma_paper": self.gamma_paper,
            "gamma_exact": self.gamma_exact,
            "gamma_numeric": self.gamma_numeric,
            "numeric_method": self.numeric_method,
            "spanning_tree": self.spanning_tree,
            "roots": list(self.roots),
            "stable": self.stable,
            "max_real_nonzero": self.max_real_nonzero,
            "num_agents": len(self.agents),
            "agents": list(self.agents),
            "eigenvalues": _pairs(self.eigenvalues),
            "mu": _pairs(self.mu),
        }


def _sorted(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((-values.imag, -values.real))]


def closed_loop_eigenvalues(
    spectrum: LaplacianSpectrum, gamma: float, *, beta: float = 0.0
) -> np.ndarray:
    """All ``2K`` eigenvalues of Gamma: two sigmas per nonzero ``mu``, ``{0, -beta}`` per zero."""
    zeros = np.tile(np.array([0.0, 0.0 - beta], dtype=complex), spectrum.num_zero) + 0.0
    return _sorted(np.concatenate([sigma_pairs(spectrum.nonzero, gamma, beta=beta).ravel(), zeros]))


def default_gain(gamma_exact: float | None) -> float:
    """The gain :func:`analyze` evaluates at when none is given.

    Twice the exact threshold, comfortably stable; 1 when the threshold is 0
    (every positive gain works) or undefined (no spanning tree).

    Examples
    --------
    >>> default_gain(0.7), default_gain(0.0), default_gain(None)
    (1.4, 1.0, 1.0)
    """
    return 2.0 * gamma_exact if gamma_exact else 1.0


def analyze(
    topology: Topology,
    *,
    gamma: float | None = None,
    beta: float = 0.0,
    numeric: NumericMethod = "auto",
) -> StabilityReport:
    """Thresholds, eigenvalues and the verdict for ``topology`` at gain ``gamma``.

    Parameters
    ----------
    topology : Topology
    gamma : float or None
        The velocity-consensus gain of eq. (19); None: :func:`default_gain`.
    beta : float
        Absolute velocity damping (the lower-right block ``-gamma L - beta I``).
    numeric : {"auto", "gamma-matrix", "sigma-formula"}
        Method of ``gamma_numeric``.

    Examples
    --------
    >>> from dpcopt.topology import Topology
    >>> r = analyze(Topology(("a", "b"), [[0, 0], [0, 0]]), gamma=5.0)
    >>> r.spanning_tree, r.stable, r.gamma_exact
    (False, False, None)
    """
    if not isinstance(topology, Topology):
        raise TypeError(f"expected a Topology, got {type(topology).__name__}")
    beta = check_gain(beta, "beta")
    spectrum = laplacian_spectrum(topology)
    tree = spectrum.has_spanning_tree
    g_exact = exact_threshold(spectrum.nonzero, beta=beta) if tree else None
    g_paper = paper_threshold(spectrum.nonzero) if tree else None
    g_numeric, method = numeric_threshold(topology, beta=beta, method=numeric, spectrum=spectrum)
    given = gamma is not None
    gain = check_gain(gamma, "gamma") if given else default_gain(g_exact)
    mu = _sorted(np.concatenate([np.zeros(spectrum.num_zero, complex), spectrum.nonzero]))
    roots = tuple(topology.agents[i] for i in spectrum.blocks[spectrum.sources[0]]) if tree else ()
    return StabilityReport(
        agents=topology.agents,
        gamma=gain,
        gamma_given=given,
        beta=beta,
        gamma_paper=g_paper,
        gamma_exact=g_exact,
        gamma_numeric=g_numeric,
        numeric_method=method,
        spanning_tree=tree,
        roots=roots,
        stable=tree and hurwitz_stable(spectrum.nonzero, gain, beta=beta),
        max_real_nonzero=max_real_nonzero(spectrum, gain, beta=beta),
        eigenvalues=closed_loop_eigenvalues(spectrum, gain, beta=beta),
        mu=mu,
    )


def _max_or_none(values: list[float | None]) -> float | None:
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


@dataclass(frozen=True)
class SwitchingStabilityReport:
    """Each mode of a switching topology and its union graph, at one common gain.

    ``stable`` is True when every mode is stable: necessary for stability
    under arbitrary switching, not sufficient (:data:`SWITCHING_NOTE`).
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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; the thresholds are maxima over the modes, the eigenvalues per mode."""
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
    numeric: NumericMethod = "auto",
) -> SwitchingStabilityReport:
    """:func:`analyze` for every mode and for the union graph, at one gain.

    Without ``gamma`` every mode is evaluated at :func:`default_gain` of the
    largest exact threshold over the modes.

    Examples
    --------
    >>> from dpcopt.topology import SwitchingTopology, Topology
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
        first = [analyze(t, beta=beta, numeric=numeric) for t in switching.topologies]
        gamma = default_gain(_max_or_none([m.gamma_exact for m in first]))
        given = False
    else:
        given = True
    windows = []
    for t0, t1, topo in switching.windows:
        report = analyze(topo, gamma=gamma, beta=beta, numeric=numeric)
        if not given:
            report = _as_default(report)
        windows.append((t0, t1, report))
    union = analyze(switching.union(), gamma=gamma, beta=beta, numeric=numeric)
    return SwitchingStabilityReport(tuple(windows), union if given else _as_default(union))


def _as_default(report: StabilityReport) -> StabilityReport:
    return replace(report, gamma_given=False)
