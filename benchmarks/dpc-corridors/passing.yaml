# A corridor with a two-cell passing place above it (MAPF rules): one agent
# steps up and down again, optimum 7 + 5 = 12.
name: passing
map: {rows: ["@@..@@", "......"]}
moves: 4
cost: time
agents:
  - {name: a, start: [0, 1], goal: [5, 1]}
  - {name: b, start: [5, 1], goal: [0, 1]}
constraints: {separation: 1.0, separation_check: steps}
