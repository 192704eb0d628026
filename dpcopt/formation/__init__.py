"""Formation analysis: communication topologies, the closed loops' spectra and stability, energy.

- :mod:`~dpcopt.formation.topology`: :class:`Topology` (who uses whose
  information) and :class:`SwitchingTopology`, and the topologies of a scenario;
- :mod:`~dpcopt.formation.topology_files`: the topology file format
  (:func:`load_topology`, :func:`topology_from_mapping`);
- :mod:`~dpcopt.formation.spectrum`: pure kernels, the eigenvalues of ``-L``
  and ``-(L + B)`` and the gain thresholds;
- :mod:`~dpcopt.formation.stability`: :func:`analyze` reports the
  **consensus loop** on ``L`` and, given pinning gains, the **pinned loop** on
  ``L + B`` that :mod:`dpcopt.control` runs; :func:`analyze_switching` does
  so per mode;
- :mod:`~dpcopt.formation.lq`: the energy cost J of eq. (11) and its optimum
  (imported on its own, ``from dpcopt.formation.lq import lq_summary``, as it
  loads CasADi).

The figures are in :mod:`dpcopt.plotting.formation` (``report.plot()``).

Examples
--------
>>> import numpy as np
>>> from dpcopt.formation import Topology, analyze
>>> cycle = Topology(tuple("abcd"), np.roll(np.eye(4), 1, axis=1))
>>> r = analyze(cycle, gamma=1.0, pinning=[1, 0, 0, 0])
>>> round(r.gamma_exact, 3), round(r.pinned.gamma_exact, 3)
(0.707, 0.543)
"""

from dpcopt.formation.stability import (
    PinnedLoopReport,
    StabilityReport,
    analyze,
)
from dpcopt.formation.switching import SwitchingStabilityReport, analyze_switching
from dpcopt.formation.topology import (
    SwitchingTopology,
    Topology,
    switching_topology_from_scenario,
    topology_from_scenario,
)
from dpcopt.formation.topology_files import load_topology, topology_from_mapping

__all__ = [
    "Topology",
    "SwitchingTopology",
    "topology_from_scenario",
    "switching_topology_from_scenario",
    "load_topology",
    "topology_from_mapping",
    "analyze",
    "analyze_switching",
    "StabilityReport",
    "PinnedLoopReport",
    "SwitchingStabilityReport",
]
