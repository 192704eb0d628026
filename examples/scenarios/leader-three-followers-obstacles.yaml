# The same team through a wall with a two-cell gap: the formation has to
# squeeze through in single file while staying in range of the leader.
name: leader-three-followers-obstacles
map:
  rows:
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
    - ".......@@..@@..."
    - ".......@@..@@..."
    - ".......@@......."
    - ".......@@......."
    - "................"
    - "................"
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
    - ".......@@......."
moves: 8
cost: distance
agents:
  - {name: leader, start: [2, 7], goal: [13, 8]}
  - {name: f1,     start: [1, 5], goal: [14, 10]}
  - {name: f2,     start: [1, 9], goal: [14, 6]}
  - {name: f3,     start: [0, 7], goal: [15, 8]}
constraints:
  separation: 1.0
  separation_check: motion
  communication:
    distance: 4.0
    pairs: [[leader, f1], [leader, f2], [leader, f3]]
