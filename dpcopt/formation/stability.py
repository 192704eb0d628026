"""Does a gain make the formation converge? Two loops, three thresholds each.

The **consensus loop** is the closed loop of the formation law (19) without
the avoidance term, ``Gamma = [[0, I], [-L, -gamma L - beta I]]``: the paper's
analysis, in which the team agrees on a common motion. The **pinned loop**
replaces ``L`` by ``L + B``, ``B = diag(b)`` with ``b_k > 0`` for the agents
that track their reference (the leader): the loop :mod:`dpcopt.control`
actually runs, whose error goes to zero. The two thresholds differ (directed
4-cycle, one agent pinned with ``b = 1``: 0.7071 for consensus, 0.5433
pinned); :func:`analyze` reports the pinned loop in
:attr:`StabilityReport.pinned` when given ``pinning``.

Consensus: the team reaches consensus iff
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
no gain works: the thresholds are None and ``stable`` is False. The pinned
loop has no structural zero when every agent hears (directly or not) a
pinned agent; otherwise no gain makes its error vanish.

Examples
--------
>>> import numpy as np
>>> from dpcopt.formation.topology import Topology
>>> cycle = Topology(("a", "b", "c", "d"), np.roll(np.eye(4), 1, axis=1))
>>> r = analyze(cycle, gamma=1.0)
>>> round(r.gamma_exact, 4), round(r.gamma_paper, 4), round(r.gamma_numeric, 4)
(0.7071, 1.4142, 0.7071)
>>> r.stable, analyze(cycle, gamma=0.5).stable
(True, False)
>>> p = analyze(cycle, gamma=0.6, pinning=[1, 0, 0, 0]).pinned
>>> round(p.gamma_exact, 4), round(p.gamma_numeric, 4), p.stable
(0.5433, 0.5433, True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dpcopt.formation.spectrum import (
    LaplacianSpectrum,
    NumericMethod,
    check_gain,
    check_pinning,
    exact_threshold,
    hurwitz_stable,
    laplacian_spectrum,
    max_real_nonzero,
    numeric_threshold,
    paper_threshold,
    sigma_pairs,
)
from dpcopt.formation.topology import Topology

__all__ = [
    "PinnedLoopReport",
    "StabilityReport",
    "analyze",
    "default_gain",
    "closed_loop_eigenvalues",
]


def _pairs(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def _readonly(values: np.ndarray) -> np.ndarray:
    values = np.array(values, dtype=complex)
    values.setflags(write=False)
    return values


@dataclass(frozen=True)
class PinnedLoopReport:
    """The pinned loop ``[[0, I], [-(L + B), -gamma (L + B) - beta I]]`` at the report's gain.

    This is the loop :mod:`dpcopt.control` runs: the pinned agents
    (``b_k > 0``) track their reference, the others their neighbours.

    Attributes
    ----------
    pinning : ndarray, shape (K,)
        The gains ``b_k`` (``B = diag(b)``).
    pinned_agents : tuple of str
        The agents with ``b_k > 0``.
    gamma_paper, gamma_exact, gamma_numeric : float or None
        The three thresholds of the consensus loop's report, on the
        eigenvalues of ``-(L + B)``; None when some agent hears no pinned agent.
    numeric_method : {"gamma-matrix", "sigma-formula"}
    reached : bool
        Every agent hears, directly or not, a pinned agent (``L + B`` is nonsingular).
    stable : bool
        ``reached`` and every eigenvalue of the loop in the open left half-plane.
    max_real : float or None
        The largest real part of the loop's eigenvalues (none are structural).
    eigenvalues : ndarray of complex, shape (2K,)
        The loop's eigenvalues, sorted by decreasing real part.
    mu : ndarray of complex, shape (K,)
        The eigenvalues of ``-(L + B)``, sorted by decreasing real part.

    Raises
    ------
    ValueError
        When ``eigenvalues`` is not ``(2K,)`` or ``mu`` not ``(K,)``.

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.formation.topology import Topology
    >>> cycle = Topology(("a", "b", "c", "d"), np.roll(np.eye(4), 1, axis=1))
    >>> p = analyze(cycle, gamma=0.6, pinning=[1, 0, 0, 0]).pinned
    >>> p.pinned_agents, p.reached, p.stable, p.eigenvalues.shape
    (('a',), True, True, (8,))
    """

    pinning: np.ndarray
    pinned_agents: tuple[str, ...]
    gamma_paper: float | None
    gamma_exact: float | None
    gamma_numeric: float | None
    numeric_method: str
    reached: bool
    stable: bool
    max_real: float | None
    eigenvalues: np.ndarray
    mu: np.ndarray

    def __post_init__(self) -> None:
        pin = np.array(self.pinning, dtype=float)
        pin.setflags(write=False)
        object.__setattr__(self, "pinning", pin)
        object.__setattr__(self, "eigenvalues", _readonly(self.eigenvalues))
        object.__setattr__(self, "mu", _readonly(self.mu))
        if self.eigenvalues.shape != (2 * pin.size,) or self.mu.shape != pin.shape:
            raise ValueError(f"expected {2 * pin.size} eigenvalues and {pin.size} mu")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the ``pinned`` object of ``dpcopt stability --json``.

        Returns
        -------
        dict of str to Any
            ``loop`` (``"L + B"``), every field (arrays as lists), complex
            numbers as ``[re, im]`` pairs.

        Examples
        --------
        >>> from dpcopt.formation.topology import Topology
        >>> d = analyze(Topology.complete(("a", "b")), gamma=1.0, pinning=[1, 0]).pinned.to_dict()
        >>> d["loop"], d["pinned_agents"], d["reached"], d["gamma_exact"]
        ('L + B', ['a'], True, 0.0)
        """
        return {
            "loop": "L + B",
            "pinning": self.pinning.tolist(),
            "pinned_agents": list(self.pinned_agents),
            "gamma_paper": self.gamma_paper,
            "gamma_exact": self.gamma_exact,
            "gamma_numeric": self.gamma_numeric,
            "numeric_method": self.numeric_method,
            "reached": self.reached,
            "stable": self.stable,
            "max_real": self.max_real,
            "eigenvalues": _pairs(self.eigenvalues),
            "mu": _pairs(self.mu),
        }


@dataclass(frozen=True)
class StabilityReport:
    """The result of :func:`analyze` for one topology at one gain.

    The flat fields describe the **consensus loop** on ``L``; ``pinned`` the
    **pinned loop** on ``L + B`` when :func:`analyze` was given ``pinning``.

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
        :func:`dpcopt.formation.spectrum.numeric_threshold`).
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
    pinned : PinnedLoopReport or None
        The pinned loop, when pinning gains were given.

    Raises
    ------
    ValueError
        When ``eigenvalues`` is not ``(2K,)``, or ``pinned`` has not ``K`` gains.

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> r = analyze(Topology.complete(("a", "b", "c")))
    >>> r.gamma, r.gamma_given, r.roots, r.mu.real.tolist()
    (1.0, False, ('a', 'b', 'c'), [0.0, -3.0, -3.0])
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
    pinned: PinnedLoopReport | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "eigenvalues", _readonly(self.eigenvalues))
        object.__setattr__(self, "mu", _readonly(self.mu))
        if self.pinned is not None and self.pinned.pinning.shape != (len(self.agents),):
            raise ValueError(f"expected {len(self.agents)} pinning gains")
        if self.eigenvalues.shape != (2 * len(self.agents),):
            raise ValueError(
                f"expected {2 * len(self.agents)} eigenvalues, got {self.eigenvalues.shape}"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the keys of ``dpcopt stability --json``.

        Returns
        -------
        dict of str to Any
            ``switching`` (False), every field (arrays as lists, complex
            numbers as ``[re, im]`` pairs), ``num_agents``, and ``pinned``
            (:meth:`PinnedLoopReport.to_dict`, or None).

        Examples
        --------
        >>> from dpcopt.formation.topology import Topology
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
            "pinned": None if self.pinned is None else self.pinned.to_dict(),
        }

    def plot(self, *, ax: Any = None, **kw: Any) -> Any:
        """:func:`dpcopt.plotting.plot_stability` of this report (eigenvalues; decay vs gain).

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
        >>> from dpcopt.formation.topology import Topology
        >>> panels = analyze(Topology.complete(("a", "b")), gamma=1.0).plot(points=20)
        >>> panels.names
        ('eigenvalues', 'gain')
        >>> plt.close(panels.figure)
        """
        from dpcopt.plotting.formation import plot_stability

        return plot_stability(self, ax=ax, **kw)


def _sorted(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((-values.imag, -values.real))]


def closed_loop_eigenvalues(
    spectrum: LaplacianSpectrum, gamma: float, *, beta: float = 0.0
) -> np.ndarray:
    """All ``2K`` eigenvalues of Gamma: two sigmas per nonzero ``mu``, ``{0, -beta}`` per zero.

    Parameters
    ----------
    spectrum : LaplacianSpectrum
        From :func:`~dpcopt.formation.spectrum.laplacian_spectrum`.
    gamma : float
        The velocity gain.
    beta : float, default 0.0
        The damping.

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(2K,)``, sorted by decreasing real part (then
        decreasing imaginary part).

    Examples
    --------
    >>> from dpcopt.formation.spectrum import laplacian_spectrum
    >>> from dpcopt.formation.topology import Topology
    >>> closed_loop_eigenvalues(laplacian_spectrum(Topology.complete(("a", "b"))), 1.0).tolist()
    [0j, 0j, (-1+1j), (-1-1j)]
    """
    zeros = np.tile(np.array([0.0, 0.0 - beta], dtype=complex), spectrum.num_zero) + 0.0
    return _sorted(np.concatenate([sigma_pairs(spectrum.nonzero, gamma, beta=beta).ravel(), zeros]))


def default_gain(*thresholds: float | None) -> float:
    """The gain :func:`analyze` evaluates at when none is given.

    Twice the largest exact threshold (of the consensus and, when pinned, the
    pinned loop), comfortably stable; 1 when they are 0 (every positive gain
    works) or undefined (no spanning tree).

    Parameters
    ----------
    *thresholds : float or None
        Exact thresholds; None ones are ignored.

    Returns
    -------
    float
        ``2 max(thresholds)``, or 1.0 when that maximum is 0 or there is none.

    Examples
    --------
    >>> default_gain(0.7), default_gain(0.0), default_gain(None), default_gain(0.5, 0.6)
    (1.4, 1.0, 1.0, 1.2)
    """
    largest = max((t for t in thresholds if t is not None), default=0.0)
    return 2.0 * largest if largest else 1.0


def analyze(
    topology: Topology,
    *,
    gamma: float | None = None,
    beta: float = 0.0,
    pinning: Any = None,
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
    pinning : array_like, shape (K,), optional
        Pinning gains ``b_k >= 0`` (``dpcopt.control``: ``control.pinning``
        for the leader, 0 for the others). Given: the report's ``pinned``
        describes the loop on ``L + B``.
    numeric : {"auto", "gamma-matrix", "sigma-formula"}
        Method of ``gamma_numeric``.

    Returns
    -------
    StabilityReport

    Raises
    ------
    InputError
        A negative or non-finite gain, or pinning gains of the wrong shape.
    TypeError
        When ``topology`` is not a :class:`Topology`.

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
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
    pin = None if pinning is None else check_pinning(pinning, topology.num_agents)
    pinned_spectrum = None if pin is None else laplacian_spectrum(topology, pinning=pin)
    pinned_exact = (
        exact_threshold(pinned_spectrum.nonzero, beta=beta)
        if pinned_spectrum is not None and pinned_spectrum.has_spanning_tree
        else None
    )
    given = gamma is not None
    gain = check_gain(gamma, "gamma") if given else default_gain(g_exact, pinned_exact)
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
        pinned=None
        if pin is None
        else _pinned_loop(topology, pin, pinned_spectrum, pinned_exact, gain, beta, numeric),
    )


def _pinned_loop(
    topology: Topology,
    pin: np.ndarray,
    spectrum: LaplacianSpectrum,
    g_exact: float | None,
    gain: float,
    beta: float,
    numeric: NumericMethod,
) -> PinnedLoopReport:
    reached = spectrum.has_spanning_tree
    g_numeric, method = numeric_threshold(
        topology, beta=beta, pinning=pin, method=numeric, spectrum=spectrum
    )
    mu = _sorted(np.concatenate([np.zeros(spectrum.num_zero, complex), spectrum.nonzero]))
    return PinnedLoopReport(
        pinning=pin,
        pinned_agents=tuple(a for a, b in zip(topology.agents, pin) if b > 0),
        gamma_paper=paper_threshold(spectrum.nonzero) if reached else None,
        gamma_exact=g_exact,
        gamma_numeric=g_numeric,
        numeric_method=method,
        reached=reached,
        stable=reached and hurwitz_stable(spectrum.nonzero, gain, beta=beta),
        max_real=max_real_nonzero(spectrum, gain, beta=beta),
        eigenvalues=closed_loop_eigenvalues(spectrum, gain, beta=beta),
        mu=mu,
    )
