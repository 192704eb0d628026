"""One name, one meaning: a public class name means one class across dpcopt and formulations."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import dpcopt
import formulations

# Clashes that predate this check, each still to be resolved by its owner; a new one fails.
KNOWN = {"Context", "Agent", "Topology"}


def _public_classes() -> dict[str, set[tuple[str, str]]]:
    seen: dict[str, set[tuple[str, str]]] = {}
    for pkg in (dpcopt, formulations):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name.endswith("__main__"):
                continue
            module = importlib.import_module(info.name)
            for name in getattr(module, "__all__", ()):
                obj = getattr(module, name, None)
                if inspect.isclass(obj):
                    seen.setdefault(name, set()).add((obj.__module__, obj.__qualname__))
    return seen


def test_public_class_names_have_one_meaning():
    clashes = {n: s for n, s in _public_classes().items() if len(s) > 1 and n not in KNOWN}
    assert clashes == {}


def test_simulation_protocol_is_not_named_like_the_result():
    from dpcopt.control.result import SimulationResult
    from dpcopt.plotting import simulation

    assert not hasattr(simulation, "SimulationResult")
    # The real result carries every member the figures read through the protocol.
    members = {"t", "position", "desired", "names", "config", "num_agents", "dimension"}
    members |= {"tracking_error"}
    declared = set(simulation.SimulationLike.__annotations__) | {
        n for n in vars(simulation.SimulationLike) if not n.startswith("_")
    }
    assert declared == members
    fields = set(SimulationResult.__dataclass_fields__) | set(dir(SimulationResult))
    assert members <= fields


def test_lq_error_is_eq_11s_e_k_from_the_estimate_not_the_tracking_error():
    """``e_k = eta_kd - eta_hat_k`` (eq. 11); the tracking error ``eps_k`` uses the true position."""
    import numpy as np

    from dpcopt.control import ControlConfig, Desired, PiecewiseLinearReference, simulate
    from dpcopt.formation.lq import lq_cost, lq_summary
    from dpcopt.formation.topology import Topology

    ref = PiecewiseLinearReference.waypoints([(0.0, 0.0)], speed=1.0)
    run = simulate(
        ControlConfig(
            names=("a",),
            position=[[2.0, 0.0]],
            estimate=[[2.5, -1.0]],  # one agent, no links: the estimation error stays put
            desired=Desired(ref, [[0.0, 0.0]]),
            topology=Topology.complete(("a",)),
            duration=1.0,
            step=0.1,
        )
    )
    eps = run.tracking_error()
    assert np.abs(run.estimation_error()).max() > 0.4
    e = eps - run.estimation_error()
    np.testing.assert_allclose(e, run.desired - run.estimate)
    j = lq_summary(run)["lq_cost"]
    assert j == lq_cost(run.t, e, run.control)
    assert abs(j - lq_cost(run.t, eps, run.control)) > 1e-3
