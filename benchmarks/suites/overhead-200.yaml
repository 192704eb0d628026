# 200 tasks of a few milliseconds: the engine's own cost per task (benchmarks/bench_sweep.py overhead).
name: overhead-200
time_limit: 10
scenarios:
  - generate: {family: formation, agents: 2, size: [5, 5], obstacles: 0.0, count: 200, seed: 1}
methods: [independent]
