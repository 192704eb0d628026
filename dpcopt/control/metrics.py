"""Metrics of a run: the paper's Table 1 and Table 2 quantities and more.

Definitions (all distances in metres, times in seconds):

- tracking error ``eps_k(t) = eta_kd(t) - eta_k(t)``: desired position
  (reference + offset) minus true position, per axis (the paper's Table 1);
  not eq. (11)'s output error ``e_k = eta_kd - eta_hat_k``, which uses the
  estimate (:mod:`dpcopt.formation.lq`);
- approach time: the first recorded time from which ``max_k ||eps_k||`` stays
  at or below ``approach_tolerance`` until the end (``None`` if never);
  first arrival: the first recorded time it is at or below the tolerance;
  formation approach time: the same for the shape error ``eps_k - eps_leader``;
- distances between agents are true distances; ``min_distance`` covers every
  integration step (pairs closer than ``R``) and every recorded sample (all
  pairs); the settled window starts at ``settle_time`` (default: the
  approach time) and uses the recorded samples;
- ``neighbour_distance_settled``: range over the settled window of each
  agent's distance to its nearest neighbour (what a formation's spacing is);
- breaches: events of a pair closer than ``r``; obstacle breaches: an agent
  closer than ``obstacle_r`` to an obstacle; entries: inside one;
- estimation error ``eta_tilde_k = eta_hat_k - eta_k``; for a fixed topology with a
  spanning tree eq. (15) predicts its common limit ``w^T eta_tilde(0)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dpcopt.control.estimator import left_null_vector
from dpcopt.control.law import gamma_threshold
from dpcopt.control.result import SimulationResult
from dpcopt.formation.topology import Topology
from dpcopt.result import jsonable  # re-exported: it was defined here first

__all__ = ["run_metrics", "approach_time", "pair_distance_range", "jsonable", "TRACKING_ERROR"]

TRACKING_ERROR = "desired position (reference + offset) minus true position, per axis, metres"
_CHUNK = 256


def approach_time(t: np.ndarray, error: np.ndarray, tolerance: float) -> float | None:
    """First ``t[i]`` from which ``error[i:] <= tolerance`` throughout.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s), shape ``(n,)``, increasing.
    error : numpy.ndarray
        An error per sample (m), shape ``(n,)`` (e.g. ``max_k ||eps_k||``).
    tolerance : float
        The error at or below which the team counts as arrived (m).

    Returns
    -------
    float or None
        That time (``t[0]`` when the error never exceeds the tolerance);
        None when the last sample is above it.

    Examples
    --------
    >>> import numpy as np
    >>> approach_time(np.arange(5.0), np.array([3.0, 0.1, 2.0, 0.2, 0.1]), 0.5)
    3.0
    """
    above = np.flatnonzero(np.asarray(error) > tolerance)
    if len(above) == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def pair_distance_range(position: np.ndarray) -> tuple[float, float, float, float]:
    """``(min, max)`` over samples and pairs, and the nearest-neighbour ``(min, max)``.

    Computed in chunks of samples.

    Parameters
    ----------
    position : numpy.ndarray
        True positions (m), shape ``(n, K, d)``, ``K >= 2``.

    Returns
    -------
    tuple of float
        ``(min, max, nn_min, nn_max)`` (m): the smallest and largest distance
        between two agents over all samples, and the smallest and largest
        distance from an agent to its nearest neighbour.

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([[[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]])
    >>> pair_distance_range(p)
    (1.0, 3.0, 1.0, 2.0)
    """
    n, k, _ = position.shape
    lo = nn_lo = math.inf
    hi = nn_hi = -math.inf
    off = np.eye(k, dtype=bool)
    for a in range(0, n, _CHUNK):
        p = position[a : a + _CHUNK]
        diff = p[:, :, None, :] - p[:, None, :, :]
        dist = np.sqrt(np.einsum("nkld,nkld->nkl", diff, diff))
        dist[:, off] = np.inf
        nearest = dist.min(axis=2)
        lo = min(lo, float(nearest.min()))
        nn_lo, nn_hi = min(nn_lo, float(nearest.min())), max(nn_hi, float(nearest.max()))
        dist[:, off] = -np.inf
        hi = max(hi, float(dist.max()))
    return lo, hi, nn_lo, nn_hi


def _obstacle_clearance(result: SimulationResult) -> float:
    obs = result.config.obstacles
    if not len(obs):
        return math.inf
    pts = result.position.reshape(-1, result.dimension)
    step = max(1, 200_000 // max(1, len(obs)))
    return min(float(obs.clearance(pts[a : a + step]).min()) for a in range(0, len(pts), step))


def _per_agent(result: SimulationResult, values: np.ndarray) -> dict[str, list[float]]:
    return {name: [float(v) for v in values[k]] for k, name in enumerate(result.names)}


def _estimation(result: SimulationResult) -> dict[str, Any]:
    cfg = result.config
    err = result.estimation_error()
    spread = err[-1] - err[-1].mean(axis=0)
    out: dict[str, Any] = {
        "estimation_error_final": _per_agent(result, err[-1]),
        "estimation_spread_final": float(np.sqrt(np.einsum("kd,kd->k", spread, spread).max())),
        "estimation_offset_predicted": None,
        "spanning_tree": None,
        "gamma_threshold": None,
    }
    if isinstance(cfg.topology, Topology):
        lap = cfg.topology.laplacian()
        out["spanning_tree"] = cfg.topology.has_spanning_tree()
        if out["spanning_tree"]:
            w = left_null_vector(lap)
            out["estimation_offset_predicted"] = [
                float(v) for v in w @ (cfg.estimate - cfg.position)
            ]
        out["gamma_threshold"] = gamma_threshold(lap + np.diag(cfg.pinning))
    return out


def run_metrics(result: SimulationResult) -> dict[str, Any]:
    """Everything ``dpcopt simulate --json`` reports (JSON-ready with :func:`jsonable`).

    Parameters
    ----------
    result : SimulationResult
        A finished run (see the module docstring for each quantity's definition).

    Returns
    -------
    dict of str to Any
        Keys include ``tracking_error`` (per agent ``[t, eps_x, eps_y(, eps_z)]``
        rows at ``tracking_times``), ``approach_time``, ``min_distance``
        (None for one agent), ``breaches``, ``min_obstacle_clearance`` (None
        without obstacles), the estimation quantities (``gamma_threshold``
        and the predicted offset only for a fixed :class:`Topology`), and the
        run's counters (``steps``, ``evaluations``, ``wall_time``, ...);
        floats may be ``inf``.

    Examples
    --------
    >>> from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    >>> ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    >>> run = simulate(ControlConfig(names=("a", "b"), position=[[2, 0], [0, 3]],
    ...     desired=Desired(ref, [[0, 0], [0, 2]]), topology=Topology.complete(("a", "b")),
    ...     duration=1.0, step=0.1))
    >>> m = run_metrics(run)
    >>> m["approach_time"], m["tracking_error"]["a"], m["steps"], m["gamma_threshold"]
    (None, [[0.0, -2.0, 0.0]], 10, 0.0)
    """
    cfg = result.config
    t = result.t
    err = result.tracking_error()
    norm = np.sqrt(np.einsum("nkd,nkd->nk", err, err))
    shape_err = err - err[:, cfg.leader : cfg.leader + 1]
    shape_norm = np.sqrt(np.einsum("nkd,nkd->nk", shape_err, shape_err))
    t_app = approach_time(t, norm.max(axis=1), cfg.approach_tolerance)
    t_form = approach_time(t, shape_norm.max(axis=1), cfg.approach_tolerance)
    settle = cfg.settle_time if cfg.settle_time is not None else t_app
    worst = norm.max(axis=1)
    arrived = np.flatnonzero(worst <= cfg.approach_tolerance)
    tracking = {}
    for k, name in enumerate(result.names):
        rows = []
        for tt in cfg.tracking_times:
            i = result.index_at(tt)
            rows.append([float(t[i]), *(float(v) for v in err[i, k])])
        tracking[name] = rows
    out: dict[str, Any] = {
        "separation": cfg.r,
        "tracking_error_definition": TRACKING_ERROR,
        "tracking_error": tracking,
        "final_tracking_error": _per_agent(result, err[-1]),
        "max_tracking_error_final": float(norm[-1].max()),
        "approach_tolerance": cfg.approach_tolerance,
        "approach_time": t_app,
        "first_arrival_time": float(t[arrived[0]]) if len(arrived) else None,
        "formation_approach_time": t_form,
        "settle_time": settle,
        "max_tracking_error_settled": (
            float(worst[t >= settle - 1e-9].max()) if settle is not None else None
        ),
    }
    if result.num_agents > 1:
        lo, _, _, _ = pair_distance_range(result.position)
        out["min_distance"] = min(lo, result.min_distance_steps)
        if settle is not None:
            window = result.position[t >= settle - 1e-9]
            s_lo, s_hi, nn_lo, nn_hi = pair_distance_range(window)
            out.update(
                min_distance_settled=s_lo,
                max_distance_settled=s_hi,
                neighbour_distance_settled=[nn_lo, nn_hi],
            )
        else:
            out.update(
                min_distance_settled=None,
                max_distance_settled=None,
                neighbour_distance_settled=None,
            )
    else:
        out.update(
            min_distance=None,
            min_distance_settled=None,
            max_distance_settled=None,
            neighbour_distance_settled=None,
        )
    clearance = min(_obstacle_clearance(result), result.min_obstacle_clearance_steps)
    out.update(
        breaches=result.breaches,
        breach_time=result.breach_time,
        obstacles=len(cfg.obstacles),
        obstacle_separation=cfg.obstacle_r,
        min_obstacle_clearance=clearance if len(cfg.obstacles) else None,
        obstacle_breaches=result.obstacle_breaches,
        obstacle_breach_time=result.obstacle_breach_time,
        obstacle_entries=result.obstacle_entries,
    )
    out.update(_estimation(result))
    thrust = np.sqrt(np.einsum("nkd,nkd->nk", result.control, result.control))
    out.update(
        gamma=cfg.gamma,
        max_thrust=float(thrust.max()),
        duration=cfg.duration,
        step=cfg.step,
        steps=result.steps,
        evaluations=result.evaluations,
        step_halvings=result.retries,
        guard_failures=result.guard_failures,
        neighbour_rebuilds=result.rebuilds,
        topology_switches=result.switches,
        wall_time=result.wall_time,
    )
    return out
