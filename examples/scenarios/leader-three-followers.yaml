# The paper's team: a leader and three followers crossing an open 16x16 area.
# The followers must stay within communication range pi = 4 of the leader (a
# star topology, as in the paper's Figure 1) and every vehicle keeps r = 1.
name: leader-three-followers
map: {size: [16, 16]}
moves: 8
cost: distance
agents:
  - {name: leader, start: [2, 2], goal: [13, 13]}
  - {name: f1,     start: [0, 2], goal: [13, 10]}
  - {name: f2,     start: [2, 0], goal: [10, 13]}
  - {name: f3,     start: [0, 0], goal: [15, 15]}
constraints:
  separation: 1.0
  separation_check: motion
  communication:
    distance: 4.0
    pairs: [[leader, f1], [leader, f2], [leader, f3]]
