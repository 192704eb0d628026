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
