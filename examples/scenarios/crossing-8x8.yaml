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
# Formation control (docs/control.md): `dpcopt simulate crossing-8x8.yaml
# --plan plan.json` has every vehicle track its own planned path in metres
# (10 m cells, one plan step every 5 s), listening to one neighbour on a
# directed ring. The plan keeps them a cell (10 m) apart; the avoidance
# potential guards a 4 m safe distance.
control:
  cell_size: 10.0
  leader: a
  plan: {speed: 2.0, followers: paths}
  pinning: 1.0          # every agent is pinned to its own path
  gamma: 2.0
  r: 4.0
  R: 7.0
  topology:             # [k, l]: k uses l's information
    edges: [[b, a], [c, b], [d, c], [a, d]]
