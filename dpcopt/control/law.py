"""The formation law of eq. (19), thrust saturation, and the gain threshold (20).

For agent ``k`` with desired position ``eta_kd(t)`` and velocity ``v_kd(t)``::

    U_k = - sum_l a_kl [ (eta_hat_k - eta_kd) - (eta_hat_l - eta_ld)
                         + gamma ((V_k - v_kd) - (V_l - v_ld)) ]
          - b_k [ (eta_hat_k - eta_kd) + gamma (V_k - v_kd) ] + f_k a_kd
          - sum_l dV_kl / d eta_hat_k - sum_o dV_ko / d eta_hat_k

With one reference and constant offsets every ``v_kd`` is the same and the
first line is the paper's ``gamma (V_k - V_l)``. The second line is how the
leader (``b_k > 0``, pinned) follows its reference; ``f_k a_kd`` is the
optional acceleration feed-forward of an agent that knows its reference.
Writing ``z = (eta_hat - eta_d) + gamma (V - v_d)``, the linear part is
``-(L + B) z``: one matrix product.

Examples
--------
>>> import numpy as np
>>> L = np.array([[0.0, 0.0], [-1.0, 1.0]])
>>> z = np.array([[1.0, 0.0], [0.0, 0.0]])
>>> linear_input(L, np.array([1.0, 0.0]), z).tolist()
[[-1.0, -0.0], [1.0, -0.0]]
>>> round(float(gamma_threshold(np.array([[1, -1, 0, 0], [0, 1, -1, 0], [0, 0, 1, -1], [-1, 0, 0, 1]]))), 4)
0.7071
"""

from __future__ import annotations

import math

import numpy as np

from dpcopt.formation.spectrum import exact_threshold

__all__ = ["linear_input", "saturate", "gamma_threshold"]


def linear_input(laplacian: np.ndarray, pinning: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``-(L + diag(b)) z`` for the combined error ``z`` (``(K, d)``).

    Parameters
    ----------
    laplacian : numpy.ndarray
        The Laplacian ``L``, shape ``(K, K)``.
    pinning : numpy.ndarray
        The pinning gains ``b``, shape ``(K,)``.
    z : numpy.ndarray
        ``(eta_hat - eta_d) + gamma (V - v_d)``, shape ``(K, d)``.

    Returns
    -------
    numpy.ndarray
        The linear part of the thrust, shape ``(K, d)`` (m/s^2).

    Examples
    --------
    >>> import numpy as np
    >>> linear_input(np.zeros((1, 1)), np.array([2.0]), np.array([[1.0, -1.0]])).tolist()
    [[-2.0, 2.0]]
    """
    return -(np.asarray(laplacian) @ z) - np.asarray(pinning)[:, None] * z


def saturate(thrust: np.ndarray, limit: float | None) -> np.ndarray:
    """Scale each ``T_k`` down to norm ``limit`` keeping its direction (thrust limits).

    Saturation voids the no-collision guarantee: near the barrier the
    potential's push is capped like any other.

    Parameters
    ----------
    thrust : numpy.ndarray
        The thrusts ``T_k``, shape ``(K, d)`` (m/s^2).
    limit : float or None
        The largest norm allowed (m/s^2); None: no saturation.

    Returns
    -------
    numpy.ndarray
        ``thrust`` itself when ``limit`` is None, else a new ``(K, d)`` array
        whose rows have norm ``<= limit``.

    Examples
    --------
    >>> import numpy as np
    >>> saturate(np.array([[3.0, 4.0], [0.3, 0.4]]), 1.0).tolist()
    [[0.6000000000000001, 0.8], [0.3, 0.4]]
    """
    if limit is None:
        return thrust
    norm = np.sqrt(np.einsum("kd,kd->k", thrust, thrust))
    scale = np.minimum(1.0, limit / np.maximum(norm, 1e-300))
    return thrust * scale[:, None]


def gamma_threshold(matrix: np.ndarray, *, tol: float = 1e-9) -> float:
    """The exact threshold gamma* for ``[[0, I], [-M, -gamma M]]`` (PAPER_NOTES section 3).

    ``gamma* = max |Im mu| / (|mu| sqrt(-Re mu))`` over the nonzero
    eigenvalues ``mu`` of ``-M`` (:func:`dpcopt.formation.spectrum.exact_threshold`
    at ``beta = 0``); 0 when they are all real. ``M`` is the Laplacian ``L``
    (pure consensus) or ``L + B`` (a pinned leader), which is why the zeros and
    real parts are found here with a tolerance, not over the SCCs of a topology.

    Parameters
    ----------
    matrix : numpy.ndarray
        ``M``, shape ``(K, K)``.
    tol : float, default 1e-9
        Eigenvalues with ``|mu|`` (and imaginary parts with ``|Im mu|``) below
        ``tol * max(1, max |mu|)`` count as zero.

    Returns
    -------
    float
        ``gamma*``: 0 when every nonzero ``mu`` is real (and negative);
        ``inf`` when some nonzero ``mu`` has ``Re mu >= 0`` (no gamma works).

    Examples
    --------
    >>> import numpy as np
    >>> gamma_threshold(np.array([[1.0, -1.0], [-1.0, 1.0]]))
    0.0
    >>> gamma_threshold(np.array([[-1.0]]))
    inf
    """
    mu = -np.linalg.eigvals(np.asarray(matrix, dtype=float))
    scale = max(1.0, float(np.max(np.abs(mu)))) if mu.size else 1.0
    mu = mu[np.abs(mu) > tol * scale]
    real = np.abs(mu.imag) <= tol * scale
    if np.any(real & (mu.real >= 0)) or np.any(~real & (mu.real >= -tol * scale)):
        return math.inf
    return exact_threshold(np.where(real, mu.real + 0j, mu))
