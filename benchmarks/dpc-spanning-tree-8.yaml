# DPC's distance-constrained benchmark: 8 vehicles cross the MovingAI
# map random-32-32-10 (32x32, 10% obstacles) from the top-left corner to the
# bottom-right one in a 4x2 formation of spacing 2. Communication pi = 4 on a
# spanning tree of the team (a comb: v0-v1-v2-v3, v0-v4, v4-v5-v6-v7), and
# separation r = 1 along the motion. 8 moves, Euclidean distance cost; the
# horizon is left to the planner.
name: dpc-spanning-tree-8
map: {file: ../../shared/benchmarks/movingai/maps/random-32-32-10.map}
moves: 8
cost: distance
agents:
  - {name: v0, start: [0, 0], goal: [25, 29]}
  - {name: v1, start: [2, 0], goal: [27, 29]}
  - {name: v2, start: [4, 0], goal: [29, 29]}
  - {name: v3, start: [6, 0], goal: [31, 29]}
  - {name: v4, start: [0, 2], goal: [25, 31]}
  - {name: v5, start: [2, 2], goal: [27, 31]}
  - {name: v6, start: [4, 2], goal: [29, 31]}
  - {name: v7, start: [6, 2], goal: [31, 31]}
constraints:
  separation: 1.0
  separation_check: motion
  communication:
    distance: 4.0
    pairs: [[v0, v1], [v1, v2], [v2, v3], [v0, v4], [v4, v5], [v5, v6], [v6, v7]]
