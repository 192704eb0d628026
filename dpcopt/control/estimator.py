"""The distributed position estimator of eq. (13) and its error dynamics (15).

Each agent measures only relative positions ``eta_l - eta_k`` and its own
velocity::

    d eta_hat_k / dt = V_k + l0 sum_l a_kl [ (eta_hat_l - eta_hat_k) - (eta_l - eta_k) ]

so the error ``e = eta_hat - eta`` obeys ``de/dt = -l0 (L kron I) e``, which
does not depend on the motion. On a graph with a directed spanning tree,
``e(t) -> 1 w^T e(0)``: every agent ends up with the same offset (Lemma 4,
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
    """
    return velocity - l0 * (laplacian @ (estimate - position))


def left_null_vector(laplacian: np.ndarray, *, tol: float = 1e-9) -> np.ndarray:
    """``w >= 0`` with ``w^T L = 0`` and ``sum(w) = 1``.

    Raises ``ValueError`` when the zero eigenvalue is not simple, i.e. the
    graph has no directed spanning tree and no common offset exists.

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
    """The common limit ``w^T e(0)`` (``(d,)``) of every agent's estimation error."""
    return left_null_vector(laplacian) @ np.asarray(initial_error, dtype=float)


def estimation_error(
    laplacian: np.ndarray, initial_error: np.ndarray, t: float, *, l0: float
) -> np.ndarray:
    """Closed form ``e(t) = expm(-l0 L t) e(0)`` of eq. (15), ``(K, d)``.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> estimation_error(L, np.array([[3.0], [-1.0]]), 50.0, l0=1.0).round(9).tolist()
    [[1.0], [1.0]]
    """
    lap = np.asarray(laplacian, dtype=float)
    return scipy.linalg.expm(-l0 * t * lap) @ np.asarray(initial_error, dtype=float)
