# A switching topology: a chain for the first 10 s, then a ring. Each mode is
# checked on its own and so is the union graph; per-mode checks are necessary,
# not sufficient, for the switching system.
agents: [a, b, c]
schedule:
  - {from: 0, to: 10, edges: [[b, a, 1], [c, b, 1]]}
  - {from: 11, to: 60, edges: [[a, c, 1], [b, a, 1], [c, b, 1]]}
