"""Who talks to whom during a run: fixed, scheduled, or range-based topologies.

Fixed and scheduled topologies come from :mod:`dpcopt.formation.topology`. A
:class:`RangeTopology` is the paper's "interactive switching topology":
``a_kl(t) = weight`` while ``||eta_k - eta_l|| <= range`` (true positions:
it is the acoustic link that reaches or not), else 0.

The simulator holds the topology fixed during each RK4 step, at its value at
the start of the step (sample-and-hold at the integration rate), which keeps
every step's right-hand side smooth.

Examples
--------
>>> import numpy as np
>>> rt = RangeTopology(range=2.0)
>>> rt.adjacency(np.array([[0.0, 0.0], [1.5, 0.0], [4.0, 0.0]])).tolist()
[[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import pdist, squareform

from dpcopt.formation.topology import SwitchingTopology, Topology

__all__ = ["RangeTopology", "CommunicationModel", "LinkSpec"]


@dataclass(frozen=True)
class RangeTopology:
    """Links between agents within ``range`` metres of each other.

    Parameters
    ----------
    range : float
        Communication range, > 0.
    weight : float
        ``a_kl`` of an active link, > 0.
    deaf : tuple of int, default ()
        Agent indices that use no one's information (their rows of ``A`` are
        0). A scenario's ``topology: {range: ...}`` makes the leader deaf
        unless ``leader_listens``, so that followers cannot drag it off its
        reference and its estimate roots the estimator (offset ``eta_tilde_leader(0)``).

    Raises
    ------
    ValueError
        A range or weight that is not a finite number > 0.

    Examples
    --------
    >>> RangeTopology(range=5.0, deaf=[0]).deaf
    (0,)
    >>> RangeTopology(range=0.0)
    Traceback (most recent call last):
    ...
    ValueError: expected range > 0, got 0.0
    """

    range: float
    weight: float = 1.0
    deaf: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if not (self.range > 0 and math.isfinite(self.range)):
            raise ValueError(f"expected range > 0, got {self.range!r}")
        if not (self.weight > 0 and math.isfinite(self.weight)):
            raise ValueError(f"expected weight > 0, got {self.weight!r}")
        object.__setattr__(self, "deaf", tuple(int(k) for k in self.deaf))

    def adjacency(self, position: np.ndarray) -> np.ndarray:
        """``A`` for true positions ``(K, d)``.

        Parameters
        ----------
        position : numpy.ndarray
            True positions (m), ``(K, d)``.

        Returns
        -------
        numpy.ndarray
            ``(K, K)``: ``weight`` where two agents are within ``range`` (at
            most, inclusive), else 0; zero diagonal and zero rows for ``deaf``.

        Examples
        --------
        >>> import numpy as np
        >>> RangeTopology(range=2.0, weight=0.5, deaf=(0,)).adjacency(
        ...     np.array([[0.0, 0.0], [2.0, 0.0]])).tolist()
        [[0.0, 0.0], [0.5, 0.0]]
        """
        near = squareform(pdist(position, "sqeuclidean") <= self.range * self.range)
        a = near.astype(float) * self.weight
        if self.deaf:
            a[list(self.deaf), :] = 0.0
        return a


LinkSpec = Topology | SwitchingTopology | RangeTopology


class CommunicationModel:
    """Laplacian-derived matrices for the step that starts at ``t``.

    ``matrices(t, eta)`` returns ``(M, E)`` with ``M = -(L + B)`` (the
    formation law's linear part) and ``E = -l0 L`` (the estimator), cached
    while the topology does not change. Internal to the simulator.

    Parameters
    ----------
    spec : Topology, SwitchingTopology or RangeTopology
        Who talks to whom.
    pinning : numpy.ndarray
        The pinning gains ``b``, ``(K,)`` (``B = diag(pinning)``).
    l0 : float
        The estimator gain.

    Examples
    --------
    >>> import numpy as np
    >>> from dpcopt.formation.topology import Topology
    >>> cm = CommunicationModel(Topology.complete(("a", "b")), np.array([1.0, 0.0]), 2.0)
    >>> m, e = cm.matrices(0.0, np.zeros((2, 2)))
    >>> m.tolist(), e.tolist(), cm.switches
    ([[-2.0, 1.0], [1.0, -1.0]], [[-2.0, 2.0], [2.0, -2.0]], 0)
    """

    def __init__(self, spec: LinkSpec, pinning: np.ndarray, l0: float) -> None:
        self.spec = spec
        self.pinning = np.asarray(pinning, dtype=float)
        self.l0 = float(l0)
        self._key: object = None
        self._cached: tuple[np.ndarray, np.ndarray] | None = None
        self.switches = 0

    def _from_adjacency(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lap = np.diag(a.sum(axis=1)) - a
        m = -(lap + np.diag(self.pinning))
        return m, -self.l0 * lap

    def matrices(self, t: float, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, E) = (-(L + B), -l0 L)`` for the topology at ``t`` (and ``position``).

        The same array objects come back while the topology is unchanged;
        each change counts one in ``switches`` (the first call does not).

        Parameters
        ----------
        t : float
            Time (s): picks a :class:`SwitchingTopology`'s window.
        position : numpy.ndarray
            True positions (m), ``(K, d)``: what a :class:`RangeTopology` reads.

        Returns
        -------
        tuple of numpy.ndarray
            ``(M, E)``, each ``(K, K)``.

        Examples
        --------
        >>> import numpy as np
        >>> cm = CommunicationModel(RangeTopology(range=1.0), np.array([1.0, 0.0]), 1.0)
        >>> near, far = np.array([[0.0, 0.0], [0.5, 0.0]]), np.array([[0.0, 0.0], [5.0, 0.0]])
        >>> cm.matrices(0.0, near)[1].tolist(), (cm.matrices(0.1, far)[1] + 0.0).tolist()
        ([[-1.0, 1.0], [1.0, -1.0]], [[0.0, 0.0], [0.0, 0.0]])
        >>> cm.switches
        1
        """
        spec = self.spec
        if isinstance(spec, RangeTopology):
            a = spec.adjacency(position)
            key: object = a.tobytes()
            if key != self._key:
                self._cached = self._from_adjacency(a)
        else:
            topo = spec.at(t) if isinstance(spec, SwitchingTopology) else spec
            key = id(topo)
            if key != self._key:
                self._cached = self._from_adjacency(np.asarray(topo.adjacency))
        if key != self._key:
            self.switches += self._key is not None
            self._key = key
        assert self._cached is not None
        return self._cached

    def fixed_laplacian(self) -> np.ndarray | None:
        """``L`` of a fixed topology, else ``None``.

        Returns
        -------
        numpy.ndarray or None
            ``(K, K)`` Laplacian when ``spec`` is a :class:`Topology`; None
            for switching and range topologies.

        Examples
        --------
        >>> import numpy as np
        >>> from dpcopt.formation.topology import Topology
        >>> CommunicationModel(Topology.complete(("a", "b")), np.zeros(2), 1.0).fixed_laplacian().tolist()
        [[1.0, -1.0], [-1.0, 1.0]]
        >>> CommunicationModel(RangeTopology(range=1.0), np.zeros(2), 1.0).fixed_laplacian() is None
        True
        """
        if isinstance(self.spec, Topology):
            return self.spec.laplacian()
        return None
