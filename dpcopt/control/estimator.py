"""The distributed position estimator of eq. (13) and its error dynamics (15).

Each agent measures only relative positions ``eta_l - eta_k`` and its own
velocity::

    d eta_hat_k / dt = V_k + l0 sum_l a_kl [ (eta_hat_l - eta_hat_k) - (eta_l - eta_k) ]

so the error ``eta_tilde = eta_hat - eta`` obeys
``d eta_tilde/dt = -l0 (L kron I) eta_tilde``, which
does not depend on the motion. On a graph with a directed spanning tree,
``eta_tilde(t) -> 1 w^T eta_tilde(0)``: every agent ends up with the same offset (Lemma 4,
eq. 9), where ``w`` is the left null vector of ``L`` with ``sum(w) = 1``.
A leader that no one else informs (the root) imposes its own initial error.

Examples
--------
>>> import numpy as np
>>> L = np.array([[0.0, 0.0], [-1.0, 1.0]])        # b uses a's information
>>> left_null_vector(L).tolist()
[1.0, 0.0]
>>> estimation_offset(L, np.array([[2.0, 0.0], [-5.0, 1.0]])).tolist()
[2.0, 0.0]
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["estimator_rate", "left_null_vector", "estimation_offset", "estimation_error"]


def estimator_rate(
    velocity: np.ndarray,
    estimate: np.ndarray,
    position: np.ndarray,
    laplacian: np.ndarray,
    *,
    l0: float,
) -> np.ndarray:
    """``d eta_hat / dt`` of eq. (13) for ``(K, d)`` arrays.

    ``sum_l a_kl [(eta_hat_l - eta_hat_k) - (eta_l - eta_k)] = -(L e)_k``
    with ``e = eta_hat - eta``, so one matrix product does it.

    Parameters
    ----------
    velocity : numpy.ndarray
        Velocities ``V``, shape ``(K, d)`` (m/s).
    estimate : numpy.ndarray
        Estimated positions ``eta_hat``, shape ``(K, d)`` (m).
    position : numpy.ndarray
        True positions ``eta``, shape ``(K, d)`` (m).
    laplacian : numpy.ndarray
        The Laplacian ``L`` of the communication graph, shape ``(K, K)``.
    l0 : float
        The estimator gain.

    Returns
    -------
    numpy.ndarray
        ``V - l0 L (eta_hat - eta)``, shape ``(K, d)`` (m/s).

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> estimator_rate(np.zeros((2, 1)), np.array([[1.0], [0.0]]), np.zeros((2, 1)), L,
    ...                l0=2.0).tolist()
    [[-2.0], [2.0]]
    """
    return velocity - l0 * (laplacian @ (estimate - position))


def left_null_vector(laplacian: np.ndarray, *, tol: float = 1e-9) -> np.ndarray:
    """``w >= 0`` with ``w^T L = 0`` and ``sum(w) = 1``.

    Parameters
    ----------
    laplacian : numpy.ndarray
        The Laplacian ``L``, shape ``(K, K)``.
    tol : float, default 1e-9
        Relative tolerance of the null space (``rcond`` of
        :func:`scipy.linalg.null_space`); entries of ``w`` below it in absolute
        value are set to 0.

    Returns
    -------
    numpy.ndarray
        ``w``, shape ``(K,)``, summing to 1.

    Raises
    ------
    ValueError
        When the zero eigenvalue is not simple, i.e. the graph has no directed
        spanning tree and no common offset exists.

    Examples
    --------
    >>> import numpy as np
    >>> left_null_vector(np.array([[1.0, -1.0], [-1.0, 1.0]])).round(12).tolist()
    [0.5, 0.5]
    """
    lap = np.asarray(laplacian, dtype=float)
    null = scipy.linalg.null_space(lap.T, rcond=tol)
    if null.shape[1] != 1:
        raise ValueError(
            f"expected a simple zero eigenvalue of L (a directed spanning tree), found"
            f" {null.shape[1]} independent null vectors"
        )
    w = null[:, 0]
    w = w / w.sum()
    w[np.abs(w) < tol] = 0.0
    return w


def estimation_offset(laplacian: np.ndarray, initial_error: np.ndarray) -> np.ndarray:
    """The common limit ``w^T eta_tilde(0)`` (``(d,)``) of every agent's estimation error.

    Parameters
    ----------
    laplacian : numpy.ndarray
        The Laplacian ``L``, shape ``(K, K)``; its graph must have a directed
        spanning tree.
    initial_error : numpy.ndarray
        ``eta_tilde(0) = eta_hat(0) - eta(0)``, shape ``(K, d)`` (m).

    Returns
    -------
    numpy.ndarray
        The offset every ``eta_tilde_k(t)`` tends to, shape ``(d,)`` (m).

    Raises
    ------
    ValueError
        From :func:`left_null_vector`, when no directed spanning tree exists.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> estimation_offset(L, np.array([[3.0, 0.0], [-1.0, 2.0]])).round(12).tolist()
    [1.0, 1.0]
    """
    return left_null_vector(laplacian) @ np.asarray(initial_error, dtype=float)


def estimation_error(
    laplacian: np.ndarray, initial_error: np.ndarray, t: float, *, l0: float
) -> np.ndarray:
    """Closed form ``eta_tilde(t) = expm(-l0 L t) eta_tilde(0)`` of eq. (15), ``(K, d)``.

    Parameters
    ----------
    laplacian : numpy.ndarray
        The Laplacian ``L``, shape ``(K, K)`` (fixed over ``[0, t]``).
    initial_error : numpy.ndarray
        ``eta_tilde(0) = eta_hat(0) - eta(0)``, shape ``(K, d)`` (m).
    t : float
        Time (s).
    l0 : float
        The estimator gain.

    Returns
    -------
    numpy.ndarray
        ``eta_tilde(t)``, shape ``(K, d)`` (m).

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> estimation_error(L, np.array([[3.0], [-1.0]]), 50.0, l0=1.0).round(9).tolist()
    [[1.0], [1.0]]
    """
    lap = np.asarray(laplacian, dtype=float)
    return scipy.linalg.expm(-l0 * t * lap) @ np.asarray(initial_error, dtype=float)
