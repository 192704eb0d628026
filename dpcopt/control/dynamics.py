"""Double-integrator vehicles (eq. 5) and the linear part of the closed loop.

The simulator's state is one array ``S`` of shape ``(3, K, d)``:
``S[0] = eta`` (true positions), ``S[1] = eta_hat`` (estimated positions),
``S[2] = V`` (velocities), with ``d = 2`` or ``3``. Keeping the blocks in
one contiguous array lets an RK4 stage be two numpy operations, and this
order puts each block next to the ones it is combined with: the estimator
reads ``(eta, eta_hat)`` and the formation law ``(eta_hat, V)``, each as a
single ``(2K, d)`` view and a single matrix product.

:func:`linear_closed_loop` writes the closed loop without the avoidance
potential, saturation or switching as ``dx/dt = A x + c(t)`` for ``x =
vec(S)`` per coordinate; the tests compare the simulator against its matrix
exponential.

Examples
--------
>>> import numpy as np
>>> S = pack(np.zeros((2, 2)), np.ones((2, 2)), np.zeros((2, 2)))   # eta, V, eta_hat
>>> S.shape, double_integrator(S, np.zeros((2, 2)))[0].tolist()
((3, 2, 2), [[1.0, 1.0], [1.0, 1.0]])
"""

from __future__ import annotations

import numpy as np

__all__ = ["POSITION", "VELOCITY", "ESTIMATE", "pack", "double_integrator", "linear_closed_loop"]

POSITION, ESTIMATE, VELOCITY = 0, 1, 2


def pack(position: np.ndarray, velocity: np.ndarray, estimate: np.ndarray) -> np.ndarray:
    """Stack ``eta``, ``V``, ``eta_hat`` (each ``(K, d)``) into a new ``(3, K, d)`` state.

    The state's order is ``(eta, eta_hat, V)`` (see the module docstring).

    Parameters
    ----------
    position : numpy.ndarray
        True positions ``eta``, shape ``(K, d)`` (m).
    velocity : numpy.ndarray
        Velocities ``V``, shape ``(K, d)`` (m/s).
    estimate : numpy.ndarray
        Estimated positions ``eta_hat``, shape ``(K, d)`` (m).

    Returns
    -------
    numpy.ndarray
        A new float array of shape ``(3, K, d)``: ``[eta, eta_hat, V]``
        (indices :data:`POSITION`, :data:`ESTIMATE`, :data:`VELOCITY`).

    Raises
    ------
    ValueError
        When the three arrays differ in shape or are not two-dimensional.

    Examples
    --------
    >>> import numpy as np
    >>> S = pack(np.zeros((1, 2)), np.ones((1, 2)), np.full((1, 2), 2.0))
    >>> S[ESTIMATE].tolist(), S[VELOCITY].tolist()
    ([[2.0, 2.0]], [[1.0, 1.0]])
    >>> pack(np.zeros(2), np.zeros(2), np.zeros(2))
    Traceback (most recent call last):
    ...
    ValueError: expected three (K, d) arrays of one shape, got [(2,)]
    """
    shapes = {np.shape(position), np.shape(velocity), np.shape(estimate)}
    if len(shapes) != 1 or len(np.shape(position)) != 2:
        raise ValueError(f"expected three (K, d) arrays of one shape, got {sorted(shapes)}")
    return np.stack([position, estimate, velocity]).astype(float)


def double_integrator(state: np.ndarray, thrust: np.ndarray) -> np.ndarray:
    """``(d eta/dt, dV/dt) = (V, T)`` of eq. (5), as a ``(2, K, d)`` array.

    Parameters
    ----------
    state : numpy.ndarray
        The ``(3, K, d)`` state (see :func:`pack`); only ``state[VELOCITY]`` is read.
    thrust : numpy.ndarray
        The thrust (acceleration) ``T``, shape ``(K, d)`` (m/s^2).

    Returns
    -------
    numpy.ndarray
        ``[V, T]``, shape ``(2, K, d)``: the rates of position and velocity.

    Examples
    --------
    >>> import numpy as np
    >>> S = pack(np.zeros((1, 2)), np.ones((1, 2)), np.zeros((1, 2)))
    >>> double_integrator(S, np.array([[0.0, -1.0]])).tolist()
    [[[1.0, 1.0]], [[0.0, -1.0]]]
    """
    return np.stack([state[VELOCITY], thrust])


def linear_closed_loop(
    laplacian: np.ndarray, pinning: np.ndarray, *, gamma: float, l0: float
) -> np.ndarray:
    """``A`` (``3K x 3K``, one coordinate, state order ``(eta, eta_hat, V)``) without potential.

    With a reference that stands still (desired positions ``eta_d`` constant)::

        d eta/dt     = V
        dV/dt        = -(L + B) [ (eta_hat - eta_d) + gamma V ]
        d eta_hat/dt = V - l0 L (eta_hat - eta)

    so ``dx/dt = A x + c`` with ``c = (0, 0, (L + B) eta_d)``. ``B =
    diag(pinning)`` ties the pinned agents (the leader) to their reference.

    Parameters
    ----------
    laplacian : numpy.ndarray
        The graph Laplacian ``L``, shape ``(K, K)``.
    pinning : numpy.ndarray
        The pinning gains ``b_k``, shape ``(K,)`` (``B = diag(pinning)``).
    gamma : float
        The velocity gain of eq. (19).
    l0 : float
        The estimator gain of eq. (13).

    Returns
    -------
    numpy.ndarray
        ``A``, shape ``(3K, 3K)``, acting on ``(eta, eta_hat, V)`` of one
        coordinate.

    Examples
    --------
    >>> import numpy as np
    >>> A = linear_closed_loop(np.zeros((1, 1)), np.array([1.0]), gamma=2.0, l0=1.0)
    >>> (A + 0.0).tolist()
    [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, -1.0, -2.0]]
    """
    lap = np.asarray(laplacian, dtype=float)
    k = lap.shape[0]
    m = lap + np.diag(np.asarray(pinning, dtype=float))
    eye, zero = np.eye(k), np.zeros((k, k))
    return np.block(
        [
            [zero, zero, eye],
            [l0 * lap, -l0 * lap, eye],
            [zero, -m, -gamma * m],
        ]
    )
