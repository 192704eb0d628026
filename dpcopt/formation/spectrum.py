"""Spectra of the closed loops and their gain thresholds (pure kernels).

Two loops are analysed, named by the matrix ``M`` they run on:

- the **consensus loop**, ``M = L``: the paper's eq. (19) without the
  avoidance term, where the team agrees on a common motion (two structural
  zero eigenvalues for ``beta = 0``);
- the **pinned loop**, ``M = L + B`` with ``B = diag(b)``: what
  :mod:`dpcopt.control` runs, where the pinned agents (``b_k > 0``, the
  leader) also track their reference, so the error goes to zero, not to a
  common offset.

Either closed loop is ``d/dt [x; v] = Gamma [x; v]`` with ``Gamma = [[0, I],
[-M, -gamma M - beta I]]`` (per coordinate; ``beta = 0`` in the paper). Each
eigenvalue ``mu = a + ib`` of ``-M`` gives two eigenvalues of Gamma
(PAPER_NOTES section 3)::

    sigma = ((gamma mu - beta) +/- sqrt((gamma mu - beta)^2 + 4 mu)) / 2.

Numerical care: ``mu = 0`` is never detected with a tolerance. The Laplacian
is block triangular over the strongly connected components (SCCs) of the
graph (and so is ``L + B``); each source SCC (one whose agents use no one
outside it) contributes exactly one zero eigenvalue, which is removed
structurally, and the others none. In the pinned loop a source SCC with a
pinned agent contributes none either (its block is nonsingular).
Working block by block also keeps defective eigenvalues of trees and chains
exact. An eigenvalue whose imaginary part is below :data:`IMAG_RTOL` times the
Laplacian's scale (its largest row sum) is treated as real.

:mod:`dpcopt.formation.stability` builds the user-facing reports on these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from dpcopt.errors import InputError
from dpcopt.formation.topology import Topology

__all__ = [
    "LaplacianSpectrum",
    "laplacian_spectrum",
    "closed_loop_matrix",
    "sigma_pairs",
    "paper_threshold",
    "exact_threshold",
    "max_real_nonzero",
    "numeric_threshold",
    "hurwitz_stable",
    "loop_matrix",
    "max_real_curve",
    "check_pinning",
]

IMAG_RTOL = 1e-6
"""Imaginary parts below this times the Laplacian's scale count as zero."""
GAMMA_MATRIX_MAX_BLOCK = 64
"""``numeric="auto"`` forms Gamma's blocks when no SCC has more agents than this."""

NumericMethod = Literal["auto", "gamma-matrix", "sigma-formula"]

# -- spectrum ------------------------------------------------------------------


@dataclass(frozen=True)
class LaplacianSpectrum:
    """Eigenvalues of ``-M`` (``M = L``, or ``L + B``) split into the structural zeros and the rest.

    Attributes
    ----------
    nonzero : ndarray of complex
        The eigenvalues ``mu != 0`` of ``-M`` (``Re mu < 0``), imaginary parts
        below the tolerance set to 0.
    num_zero : int
        Multiplicity of ``mu = 0``: the number of source SCCs (in the pinned
        loop, of source SCCs without a pinned agent).
    scale : float
        The largest diagonal entry of ``M`` (1 when it is 0).
    blocks : tuple of ndarray
        Agent indices of each SCC.
    sources : tuple of int
        Indices into ``blocks`` of the SCCs that contribute a zero (see ``num_zero``).
    pinned : bool
        True for the spectrum of ``L + B``.

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> s = laplacian_spectrum(Topology.complete(("a", "b")))
    >>> s.num_zero, s.nonzero.tolist(), s.scale, s.has_spanning_tree
    (1, [(-2+0j)], 1.0, True)
    """

    nonzero: np.ndarray
    num_zero: int
    scale: float
    blocks: tuple[np.ndarray, ...]
    sources: tuple[int, ...]
    pinned: bool = False

    @property
    def has_spanning_tree(self) -> bool:
        """Consensus loop: one source SCC. Pinned loop: every agent hears a pinned one."""
        return self.num_zero == (0 if self.pinned else 1)


def _scc_blocks(adjacency: np.ndarray) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
    k = adjacency.shape[0]
    n, labels = connected_components(csr_matrix(adjacency), directed=True, connection="strong")
    rows, cols = np.nonzero(adjacency)
    # a_kl > 0 with l outside k's component: k's component uses outside information
    not_source = np.zeros(n, dtype=bool)
    not_source[labels[rows[labels[rows] != labels[cols]]]] = True
    order = np.argsort(labels, kind="stable")
    splits = np.flatnonzero(np.diff(labels[order])) + 1
    blocks = tuple(np.split(order, splits)) if k else ()
    return blocks, tuple(i for i in range(n) if not not_source[i])


def check_pinning(pinning: Any, k: int) -> np.ndarray:
    """``K`` finite pinning gains ``b_k >= 0`` as a float array (bad input: InputError).

    Parameters
    ----------
    pinning : array_like
        The gains, any shape with ``K`` entries (flattened).
    k : int
        ``K``, the number of agents.

    Returns
    -------
    numpy.ndarray
        The gains, float, shape ``(K,)``.

    Raises
    ------
    InputError
        Not numbers, not ``K`` of them, not finite, or negative (key ``pinning``).

    Examples
    --------
    >>> check_pinning([1, 0], 2).tolist()
    [1.0, 0.0]
    """
    try:
        b = np.array(pinning, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"expected {k} gains >= 0", key="pinning", value=pinning) from None
    if b.shape != (k,) or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise InputError(f"expected {k} finite gains >= 0", key="pinning", value=b.tolist())
    return b


def loop_matrix(topology: Topology, pinning: Any = None) -> np.ndarray:
    """``M = L`` (consensus loop, ``pinning`` None) or ``L + diag(pinning)`` (pinned loop).

    Parameters
    ----------
    topology : Topology
        The graph (``L`` from its weighted adjacency).
    pinning : array_like or None, default None
        ``K`` gains ``b_k >= 0``; None: the consensus loop.

    Returns
    -------
    numpy.ndarray
        ``M``, shape ``(K, K)`` (a new array).

    Raises
    ------
    InputError
        Bad pinning gains (see :func:`check_pinning`).

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> loop_matrix(Topology(("a", "b"), [[0, 0], [1, 0]]), [2, 0]).tolist()
    [[2.0, 0.0], [-1.0, 1.0]]
    """
    m = topology.laplacian()
    if pinning is not None:
        m += np.diag(check_pinning(pinning, topology.num_agents))
    return m


def laplacian_spectrum(topology: Topology, *, pinning: Any = None) -> LaplacianSpectrum:
    """The eigenvalues of ``-L`` (or of ``-(L + B)`` with ``pinning``), block by block over the SCCs.

    Parameters
    ----------
    topology : Topology
        The graph.
    pinning : array_like or None, default None
        ``K`` gains ``b_k >= 0`` (the pinned loop); None: the consensus loop.

    Returns
    -------
    LaplacianSpectrum
        The structural zeros counted (``num_zero``), the other eigenvalues
        listed (``nonzero``, with ``Re < 0``).

    Raises
    ------
    InputError
        Bad pinning gains.
    ArithmeticError
        When a source block's smallest eigenvalue is not numerically 0 (a
        numerical failure, not a user error).

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> chain = Topology(("a", "b", "c"), [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> s = laplacian_spectrum(chain)
    >>> s.num_zero, s.nonzero.tolist()
    (1, [(-1+0j), (-1+0j)])
    >>> p = laplacian_spectrum(chain, pinning=[2, 0, 0])
    >>> p.num_zero, sorted(p.nonzero.real.tolist())
    (0, [-2.0, -1.0, -1.0])
    """
    a = topology.adjacency
    pinned = pinning is not None
    lap = loop_matrix(topology, pinning)
    scale = float(lap.diagonal().max(initial=0.0)) or 1.0
    blocks, sources = _scc_blocks(a)
    if pinned:
        b = lap.diagonal() - a.sum(axis=1)
        # a source SCC with a pinned agent has a nonsingular block: no zero
        sources = tuple(i for i in sources if not np.any(b[blocks[i]] > 0))
    source_set = set(sources)
    values: list[np.ndarray] = []
    singles = [b[0] for i, b in enumerate(blocks) if len(b) == 1 and i not in source_set]
    values.append(-lap[singles, singles].astype(complex))
    for i, block in enumerate(blocks):
        if len(block) == 1 and i not in source_set:
            continue
        sub = lap[np.ix_(block, block)]
        if np.array_equal(sub, sub.T):
            mu = -np.linalg.eigvalsh(sub).astype(complex)
        else:
            mu = -np.linalg.eigvals(sub).astype(complex)
        if i in source_set:
            # a strongly connected Laplacian has exactly one zero eigenvalue
            j = int(np.argmin(np.abs(mu)))
            if abs(mu[j]) > 1e-6 * scale * max(1, len(block)):
                raise ArithmeticError(f"source block's smallest eigenvalue is {mu[j]}, not 0")
            mu = np.delete(mu, j)
        values.append(mu)
    nonzero = np.concatenate(values) if values else np.zeros(0, complex)
    nonzero = np.where(np.abs(nonzero.imag) <= IMAG_RTOL * scale, nonzero.real + 0j, nonzero)
    # Re mu < 0 for every nonzero eigenvalue (Gershgorin, diagonal dominance); clip rounding
    nonzero = np.minimum(nonzero.real, -np.finfo(float).tiny) + 1j * nonzero.imag
    return LaplacianSpectrum(nonzero, len(sources), scale, blocks, sources, pinned)


def closed_loop_matrix(topology: Topology, gamma: float, *, beta: float = 0.0) -> np.ndarray:
    """``Gamma = [[0, I], [-L, -gamma L - beta I]]``, shape ``(2K, 2K)``.

    The consensus loop only (``M = L``; no pinning).

    Parameters
    ----------
    topology : Topology
        The graph.
    gamma : float
        The velocity gain.
    beta : float, default 0.0
        The damping ``beta`` (0 in the paper).

    Returns
    -------
    numpy.ndarray
        ``Gamma``, shape ``(2K, 2K)``, acting on ``[x; v]`` of one coordinate.

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> closed_loop_matrix(Topology.complete(("a", "b")), 2.0).tolist()
    [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [-1.0, 1.0, -2.0, 2.0], [1.0, -1.0, 2.0, -2.0]]
    """
    lap = topology.laplacian()
    k = lap.shape[0]
    return np.block([[np.zeros((k, k)), np.eye(k)], [-lap, -gamma * lap - beta * np.eye(k)]])


def sigma_pairs(mu: np.ndarray, gamma: float, *, beta: float = 0.0) -> np.ndarray:
    """The two eigenvalues of Gamma per ``mu``: array of shape ``(2, len(mu))``.

    ``sigma = ((gamma mu - beta) +/- sqrt((gamma mu - beta)^2 + 4 mu)) / 2``
    (principal square root).

    Parameters
    ----------
    mu : numpy.ndarray
        Eigenvalues of ``-M``, shape ``(n,)``.
    gamma : float
        The velocity gain.
    beta : float, default 0.0
        The damping.

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(2, n)``: row 0 the ``+`` root, row 1 the ``-`` root.

    Examples
    --------
    >>> sigma_pairs(np.array([-4.0 + 0j]), 0.0).tolist()
    [[2j], [-2j]]
    """
    mu = np.asarray(mu, dtype=complex)
    c = gamma * mu - beta
    root = np.sqrt(c * c + 4.0 * mu)
    return np.stack([(c + root) / 2.0, (c - root) / 2.0]) + 0.0  # + 0.0: no -0.0


def _zero_mode_sigmas(num_zero: int, beta: float) -> np.ndarray:
    """Gamma's eigenvalues from ``mu = 0``: ``{0, -beta}`` per zero; the nonzero ones."""
    return np.full(num_zero if beta > 0 else 0, -beta, dtype=complex)


def max_real_nonzero(
    spectrum: LaplacianSpectrum, gamma: float, *, beta: float = 0.0
) -> float | None:
    """Largest real part of Gamma's eigenvalues other than the structural zeros (None if none).

    Each ``mu = 0`` gives Gamma the eigenvalues ``{0, -beta}``: the 0 is
    structural and left out, ``-beta`` counts when ``beta > 0``.

    Parameters
    ----------
    spectrum : LaplacianSpectrum
        From :func:`laplacian_spectrum`.
    gamma : float
        The velocity gain.
    beta : float, default 0.0
        The damping.

    Returns
    -------
    float or None
        ``max Re sigma``; negative means stable (apart from the structural
        zeros); None when there is no such eigenvalue (one agent, ``beta = 0``).

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> s = laplacian_spectrum(Topology.complete(("a", "b")))
    >>> max_real_nonzero(s, 1.0), max_real_nonzero(s, 0.0)
    (-1.0, 0.0)
    >>> max_real_nonzero(laplacian_spectrum(Topology.complete(("a",))), 1.0) is None
    True
    """
    values = np.concatenate(
        [
            sigma_pairs(spectrum.nonzero, gamma, beta=beta).ravel(),
            _zero_mode_sigmas(spectrum.num_zero, beta),
        ]
    )
    return float(values.real.max()) if values.size else None


# -- thresholds ----------------------------------------------------------------


def paper_threshold(mu: np.ndarray) -> float:
    """The paper's zeta, read as ``sqrt(2 / -Re mu)``, largest over complex ``mu`` (0 if none).

    Parameters
    ----------
    mu : numpy.ndarray
        Nonzero eigenvalues of ``-M``; only those with a nonzero imaginary
        part count.

    Returns
    -------
    float
        ``max sqrt(2 / -Re mu)`` over the complex ``mu``; 0.0 when all are real.

    Examples
    --------
    >>> round(paper_threshold(np.array([-1 + 1j, -1 - 1j, -2 + 0j])), 4)
    1.4142
    >>> paper_threshold(np.array([-2 + 0j]))
    0.0
    """
    mu = np.asarray(mu, dtype=complex)
    complex_mu = mu[mu.imag != 0]
    return float(np.sqrt(2.0 / -complex_mu.real).max()) if complex_mu.size else 0.0


def exact_threshold(mu: np.ndarray, *, beta: float = 0.0) -> float:
    """The smallest gain from which every nonzero ``mu`` gives stable sigmas.

    With ``alpha = -Re mu`` and ``b = Im mu`` stability of both sigmas is
    ``A gamma^2 + B gamma + C > 0`` with ``A = alpha |mu|^2``,
    ``B = beta (2 alpha^2 + b^2)``, ``C = alpha beta^2 - b^2`` (the complex
    Hurwitz condition of PAPER_NOTES section 3); for ``beta = 0`` the root is
    ``|b| / (|mu| sqrt(alpha))``. With ``beta = 0`` stability also needs
    ``gamma > 0``, so the threshold is a strict bound; with ``beta > 0`` and
    threshold 0, ``gamma = 0`` is stable.

    Parameters
    ----------
    mu : numpy.ndarray
        Nonzero eigenvalues of ``-M`` (``Re mu < 0``).
    beta : float, default 0.0
        The damping.

    Returns
    -------
    float
        The largest root over ``mu`` (0.0 for an empty ``mu`` or when every
        ``C >= 0``, e.g. all ``mu`` real).

    Examples
    --------
    >>> round(exact_threshold(np.array([-1 + 10j])), 3)
    0.995
    >>> exact_threshold(np.array([-1 + 1j]), beta=2.0)
    0.0
    """
    mu = np.asarray(mu, dtype=complex)
    if mu.size == 0:
        return 0.0
    alpha, b = -mu.real, mu.imag
    a2 = alpha * np.abs(mu) ** 2
    b1 = beta * (2 * alpha**2 + b**2)
    c0 = alpha * beta**2 - b**2
    disc = np.sqrt(np.maximum(b1 * b1 - 4 * a2 * c0, 0.0))
    # the cancellation-free form of (-B + sqrt(B^2 - 4AC)) / 2A
    roots = np.where(c0 < 0, -2 * c0 / np.where(c0 < 0, b1 + disc, 1.0), 0.0)
    return float(roots.max())


def hurwitz_stable(mu: np.ndarray, gamma: float, *, beta: float = 0.0) -> bool:
    """True when both sigmas of every ``mu`` in ``mu`` (all nonzero) have negative real parts.

    The complex Hurwitz test of ``s^2 + (p - i gamma b) s + (alpha - i b)``:
    ``p = beta + gamma alpha > 0`` and ``alpha p^2 + p gamma b^2 - b^2 > 0``.

    Parameters
    ----------
    mu : numpy.ndarray
        Nonzero eigenvalues of ``-M``.
    gamma : float
        The velocity gain.
    beta : float, default 0.0
        The damping.

    Returns
    -------
    bool
        True when the test holds for every ``mu`` (so also for an empty ``mu``).

    Examples
    --------
    >>> hurwitz_stable(np.array([-2 + 0j]), 0.0), hurwitz_stable(np.array([-2 + 0j]), 0.1)
    (False, True)
    """
    mu = np.asarray(mu, dtype=complex)
    alpha, b = -mu.real, mu.imag
    p = beta + gamma * alpha
    return bool(np.all((p > 0) & (alpha * p * p + p * gamma * b * b - b * b > 0)))


def check_gain(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError("expected a number", key=name, value=value)
    if not math.isfinite(value) or value < 0:
        raise InputError("expected a finite number >= 0", key=name, value=value)
    return float(value)


def _gamma_matrix_max_real(lap: np.ndarray, spectrum: LaplacianSpectrum, beta: float):
    """``gamma -> max Re`` of Gamma's eigenvalues minus its structural zeros, from LAPACK.

    Gamma is block triangular over the SCCs like L (a permutation similarity),
    so each SCC's own ``[[0, I], [-L_S, -gamma L_S - beta I]]`` is formed and
    handed to numpy, batched by size; the closed forms are not used.
    """
    zeros_per_source = 1 if beta > 0 else 2
    groups: dict[tuple[int, bool], list[np.ndarray]] = {}
    for i, block in enumerate(spectrum.blocks):
        groups.setdefault((len(block), i in spectrum.sources), []).append(block)
    stacks = {key: np.stack([lap[np.ix_(b, b)] for b in blocks]) for key, blocks in groups.items()}

    def max_real(gamma: float) -> float:
        best = -math.inf
        for (n, is_source), subs in stacks.items():
            m = subs.shape[0]
            eye = np.broadcast_to(np.eye(n), subs.shape)
            top = np.concatenate([np.zeros_like(subs), eye], axis=2)
            bottom = np.concatenate([-subs, -gamma * subs - beta * eye], axis=2)
            sig = np.linalg.eigvals(np.concatenate([top, bottom], axis=1)).reshape(m, 2 * n)
            if is_source:
                # drop the structural zeros: the eigenvalues of smallest modulus
                sig = np.take_along_axis(sig, np.argsort(np.abs(sig), axis=1), axis=1)
                sig = sig[:, zeros_per_source:]
            if sig.size:
                best = max(best, float(sig.real.max()))
        return best

    return max_real


def numeric_threshold(
    topology: Topology,
    *,
    beta: float = 0.0,
    pinning: Any = None,
    method: NumericMethod = "auto",
    rtol: float = 1e-10,
    spectrum: LaplacianSpectrum | None = None,
) -> tuple[float | None, str]:
    """Bisection for the smallest stabilizing gain on the sign of the largest nonzero real part.

    ``method="gamma-matrix"`` takes the eigenvalues of Gamma from numpy (per
    SCC block, see above); ``"sigma-formula"`` evaluates the per-mu sigmas on
    the Laplacian's eigenvalues; ``"auto"`` uses the first when no SCC has
    more than :data:`GAMMA_MATRIX_MAX_BLOCK` agents. Returns ``(threshold,
    method used)``, threshold None without a spanning tree (pinned loop,
    ``pinning`` given: when some agent hears no pinned agent). The bracket
    is found by doubling, so no closed form enters.

    Parameters
    ----------
    topology : Topology
        The graph.
    beta : float, default 0.0
        The damping, a finite number ``>= 0``.
    pinning : array_like or None, default None
        ``K`` gains ``b_k >= 0`` (the pinned loop); None: the consensus loop.
    method : {"auto", "gamma-matrix", "sigma-formula"}, default "auto"
        How the largest real part is computed (see above).
    rtol : float, default 1e-10
        Relative width of the final bisection bracket.
    spectrum : LaplacianSpectrum or None, default None
        The spectrum of the same loop, when already computed; None: computed here.

    Returns
    -------
    threshold : float or None
        The smallest stabilizing gain (the bracket's midpoint; 0.0 when
        ``gamma = 0`` is already stable); None without a spanning tree.
    method : str
        The method used (``"auto"`` resolved).

    Raises
    ------
    InputError
        A bad ``beta``, ``method`` or ``pinning``.
    ArithmeticError
        When no stabilizing gain is found below ``2^200 / sqrt(scale)``.

    Examples
    --------
    >>> from dpcopt.formation.topology import Topology
    >>> cycle = Topology(("a", "b", "c", "d"), np.roll(np.eye(4), 1, axis=1))
    >>> value, used = numeric_threshold(cycle)
    >>> round(value, 6), used
    (0.707107, 'gamma-matrix')
    """
    beta = check_gain(beta, "beta")
    if method not in ("auto", "gamma-matrix", "sigma-formula"):
        raise InputError("expected auto, gamma-matrix or sigma-formula", key="method", value=method)
    if spectrum is None:
        spectrum = laplacian_spectrum(topology, pinning=pinning)
    if method == "auto":
        largest = max(len(b) for b in spectrum.blocks)
        method = "gamma-matrix" if largest <= GAMMA_MATRIX_MAX_BLOCK else "sigma-formula"
    if not spectrum.has_spanning_tree:
        return None, method
    if method == "gamma-matrix":
        max_real = _gamma_matrix_max_real(loop_matrix(topology, pinning), spectrum, beta)
    else:

        def max_real(gamma: float) -> float:
            value = max_real_nonzero(spectrum, gamma, beta=beta)
            return -math.inf if value is None else value

    unit = 1.0 / math.sqrt(spectrum.scale)  # gains scale as 1 / sqrt(weight)
    if max_real(0.0) < -1e-12 * spectrum.scale:
        return 0.0, method
    lo, hi = 0.0, unit
    for _ in range(200):
        if max_real(hi) < 0:
            break
        lo, hi = hi, 2 * hi
    else:
        raise ArithmeticError("no stabilizing gain found below 2^200 / sqrt(scale)")
    while hi - lo > rtol * hi + 1e-14 * unit:
        mid = 0.5 * (lo + hi)
        if max_real(mid) < 0:
            hi = mid
        else:
            lo = mid
    if lo == 0.0:
        return 0.0, method  # stable at every gain probed, down to the resolution
    return 0.5 * (lo + hi), method


def max_real_curve(mu: np.ndarray, gammas: np.ndarray, *, beta: float = 0.0) -> np.ndarray:
    """Largest real part of Gamma's non-structural eigenvalues at each gain in ``gammas``.

    ``mu`` are the eigenvalues of ``-M`` with the structural zeros exactly 0
    (as in :attr:`dpcopt.formation.stability.StabilityReport.mu`). NaN where
    there is no such eigenvalue.

    Parameters
    ----------
    mu : numpy.ndarray
        Eigenvalues of ``-M``, the structural zeros exactly 0.
    gammas : numpy.ndarray
        Gains, shape ``(n,)``.
    beta : float, default 0.0
        The damping; with ``beta > 0`` each zero contributes ``-beta``.

    Returns
    -------
    numpy.ndarray
        Shape ``(n,)``: ``max Re sigma`` at each gain (NaN where none).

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
