# Two agents swap ends of a corridor with a bay beside a's start (MAPF rules).
# a waits in the bay while b passes: optimum 9 + 5 = 14, which needs horizon 9
# (the default horizon is 7: DPC must extend it).
name: bay
map: {rows: ["......", "@.@@@@"]}
moves: 4
cost: time
agents:
  - {name: a, start: [0, 0], goal: [5, 0]}
  - {name: b, start: [5, 0], goal: [0, 0]}
constraints: {separation: 1.0, separation_check: steps}
