# Four agents in a tight 2x2 formation at the top-left cross to the mirrored
# formation at the bottom-right: the corner agent must pass through the others.
# Every pair stays within pi = 3 and at least r = 1 apart (motion rule).
name: crossing-8x8
map: {size: [8, 8]}
moves: 8
cost: distance
horizon: 14
agents:
  - {name: a, start: [0, 0], goal: [7, 7]}
  - {name: b, start: [2, 0], goal: [5, 7]}
  - {name: c, start: [0, 2], goal: [7, 5]}
  - {name: d, start: [2, 2], goal: [5, 5]}
constraints:
  separation: 1.0
  separation_check: motion
  communication:
    distance: 3.0
    pairs: all
