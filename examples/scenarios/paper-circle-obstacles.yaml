# The paper's section 5, second case: the same leader and three followers on
# the same circular path, now also avoiding static obstacles (two discs and
# two blocked map cells beside the path). The planning grid is 24 x 24 cells of 5 m;
# the controller works in metres (see docs/control.md). Start cells are the
# cells the vehicles start in; the control section places them exactly so
# that the initial tracking errors equal the t = 0 row of the paper's Table 1.
name: paper-circle-obstacles
map:
  rows:                     # two blocked cells near the path: 5 m x 5 m square obstacles
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "..........@............."
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - ".......@................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
    - "........................"
agents:
  - {name: leader, start: [13, 10], goal: [18, 12]}
  - {name: f1,     start: [14, 6],  goal: [18, 13]}
  - {name: f2,     start: [21, 6],  goal: [17, 11]}
  - {name: f3,     start: [22, 8],  goal: [19, 11]}
control:
  cell_size: 5.0            # metres per cell
  step: 0.01                # s, RK4 step
  duration: 350.0           # s, as the paper's Figures 3-4
  leader: leader
  reference:                # the leader's path: 30 m circle, one lap in 350 s (0.54 m/s)
    circle: {centre: [60.0, 60.0], radius: 30.0, period: 350.0, start_angle: 0.0}
  offsets:                  # formation: followers 1.6 m around the leader, 120 degrees apart
    leader: [0.0, 0.0]
    f1: [0.0, 1.6]
    f2: [-1.3856, -0.8]
    f3: [1.3856, -0.8]
  initial:
    tracking_error:         # eps_k(0) = desired - true position: the paper's Table 1 at t = 0
      leader: [21.0, 7.0]
      f1: [20.0, 28.0]
      f2: [-19.0, 27.7]
      f3: [-20.0, 15.0]
    estimate_error:         # followers start with a wrong idea of where they are; the leader has a fix
      f1: [1.0, -0.5]
      f2: [-0.8, 0.6]
      f3: [0.5, 0.9]
  topology:                 # [k, l, w]: k uses l's information; the leader listens to no one
    edges:
      - [f1, leader, 0.2]
      - [f2, leader, 0.2]
      - [f3, leader, 0.2]
      - [f1, f2, 0.05]
      - [f2, f1, 0.05]
      - [f2, f3, 0.05]
      - [f3, f2, 0.05]
      - [f3, f1, 0.05]
      - [f1, f3, 0.05]
  pinning: 0.2              # b: the leader's gain towards the reference
  gamma: 4.0                # velocity gain of eq. (19)
  l0: 1.0                   # estimator gain of eq. (13)
  r: 1.0                    # safe distance between vehicles (m)
  R: 1.5                    # detection radius (m), below the formation spacing
  obstacles:                # discs beside the path (m); the blocked cells are added too
    - {centre: [60.0, 95.5], radius: 2.0}     # outside the circle at 90 degrees
    - {centre: [82.08, 47.25], radius: 2.0}   # inside the circle at 330 degrees
  map_obstacles: true
  obstacle_r: 0.5           # safe distance to an obstacle (m)
  obstacle_R: 2.5           # detection radius for obstacles (m)
  tracking_times: [0, 10, 20, 30, 40, 50]
  settle_time: 50.0         # Table 2 window: distances from t = 50 s on
  approach_tolerance: 0.5
