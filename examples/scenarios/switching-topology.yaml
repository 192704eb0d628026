# A switching topology: who must stay in range of whom changes over time.
# Steps 0-6 the chain a-b-c must hold (pi = 3); from step 7 on only a and c
# must stay within 4 of each other, so b is free to leave for its own goal.
name: switching-topology
map:
  rows:
    - ".........."
    - ".........."
    - "...@@@@..."
    - ".........."
    - ".........."
    - "...@@@@..."
    - ".........."
    - ".........."
    - ".........."
    - ".........."
moves: 8
cost: distance
horizon: 16
agents:
  - {name: a, start: [0, 0], goal: [9, 3]}
  - {name: b, start: [0, 2], goal: [9, 9]}
  - {name: c, start: [0, 4], goal: [9, 6]}
constraints:
  separation: 1.0
  communication:
    schedule:
      - {from: 0, to: 6,  distance: 3.0, pairs: [[a, b], [b, c]]}
      - {from: 7, to: 16, distance: 4.0, pairs: [[a, c]]}
