# The paper's leader and three followers: each follower listens to the leader
# and to one other follower; the leader listens to no one (the root of the
# spanning tree).
agents: [leader, f1, f2, f3]
edges:
  - [f1, leader, 1.0]
  - [f2, leader, 1.0]
  - [f3, leader, 1.0]
  - [f2, f1, 0.5]
  - [f3, f2, 0.5]
