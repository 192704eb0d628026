# 200 MovingAI tasks: 4 maps, 50 scenarios, dpc (two seeds), lp and independent
# (benchmarks/bench_sweep.py full; then dpcopt report).
name: movingai-200
time_limit: 15
seeds: [1, 2]
scenarios:
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/empty-8-8.map
      scens: ["../../../shared/benchmarks/movingai/scens/empty-8-8-random-[1-5].scen"]
      counts: [4, 8, 12]
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/empty-16-16.map
      scens: ["../../../shared/benchmarks/movingai/scens/empty-16-16-random-[1-5].scen"]
      counts: [4, 8, 16]
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/random-32-32-10.map
      scens: ["../../../shared/benchmarks/movingai/scens/random-32-32-10-random-[1-5].scen"]
      counts: [10, 20]
  - movingai:
      map: ../../../shared/benchmarks/movingai/maps/room-32-32-4.map
      scens: ["../../../shared/benchmarks/movingai/scens/room-32-32-4-random-[1-5].scen"]
      counts: [5, 10]
methods: [dpc, lp, independent]
