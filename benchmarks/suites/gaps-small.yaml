# A few seconds: DPC against the MILP optimum, the LP bound and the independent bound
# (notebooks/benchmark-gaps.ipynb).
name: gaps-small
time_limit: 20
scenarios:
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/empty-8-8.map
      scens: ["../../../shared/benchmarks/movingai/scens/empty-8-8-random-1.scen"]
      counts: [3, 5]
      horizon: 14
  - generate: {family: formation, agents: 3, size: [8, 8], count: 2, seed: 3, horizon: 12}
methods: [dpc, {method: milp, label: milp, options: {warm_start: dpc}}, lp, independent]
