# 40 DPC tasks of about 1-3 s each: random-32-32-10, 30-50 agents (benchmarks/bench_sweep.py speedup).
name: speedup-dpc-40
time_limit: 30
scenarios:
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/random-32-32-10.map
      scens: ["../../../shared/benchmarks/movingai/scens/random-32-32-10-random-[1-9].scen",
              "../../../shared/benchmarks/movingai/scens/random-32-32-10-random-10.scen"]
      counts: [30, 40, 45, 50]
methods: [dpc]
