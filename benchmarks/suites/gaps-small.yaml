# Under a minute: DPC against the MILP optimum, the LP bound and the independent bound
# (notebooks/benchmark-gaps.ipynb). Crowded MAPF instances and tight formations, where
# the bounds and the heuristic part ways.
name: gaps-small
time_limit: 5
scenarios:
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/empty-8-8.map
      scens: ["../../../shared/benchmarks/movingai/scens/empty-8-8-random-1.scen"]
      counts: [16]
  - generate: {family: formation, agents: 4, size: [8, 8], communication: 2.0, count: 3, seed: 3}
methods:
  - dpc
  - milp
  - {method: lp, options: {interface: highspy}}
  - independent
