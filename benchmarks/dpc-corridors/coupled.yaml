# A corridor with a bay in the middle (MAPF rules): neither agent can resolve
# the conflict alone (one waits a step while the other ducks): optimum 5 + 6 = 11.
# One weight per pair never breaks this deadlock; per-step weights do.
name: coupled
map: {rows: [".....", "@@.@@"]}
moves: 4
cost: time
agents:
  - {name: a, start: [0, 0], goal: [4, 0]}
  - {name: b, start: [4, 0], goal: [0, 0]}
constraints: {separation: 1.0, separation_check: steps}
