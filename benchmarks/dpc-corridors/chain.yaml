# A two-agent communication chain (pi = 2) around a wall two cells thick: b
# must bend over the top (10 instead of 8) while a waits: optimum 6 + 10 = 16.
name: chain
map: {rows: [".......", ".@@@@@.", ".@@@@@.", "......."]}
moves: 4
cost: distance
agents:
  - {name: a, start: [0, 0], goal: [6, 0]}
  - {name: b, start: [0, 2], goal: [6, 2]}
constraints:
  separation: 0
  communication: {distance: 2.0, pairs: all}
