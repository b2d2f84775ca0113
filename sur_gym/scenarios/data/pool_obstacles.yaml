# Pool experiment: horizontal-plane avoidance of two posts and one moving obstacle.
schema: sur-scenario/1
name: pool_obstacles
description: >-
  Real-pool avoidance experiment in the horizontal plane: a level 7.1 m path at 0.4 m
  depth with two legs joined by a short cross leg. The moving obstacle OM1 (0.35 m
  diameter, a full-depth post) shuttles across the first leg at 0.08 m/s and is met
  first (a robot cruising at 0.18 m/s would hit it at about 7 s); the static posts
  OS1 and OS2 (0.1 m diameter, full depth) stand on the first and the cross leg. About
  39 s at 0.18 m/s. The paper gives neither the pool size nor positions; the
  5 x 3.5 x 1.2 m pool and the layout are our design after Figs. 14-15.
paper_ref: "Sect. 5.3, Figs. 14-15"
bounds:
  type: pool
  min_m: [0.0, 0.0, -1.2]
  max_m: [5.0, 3.5, 0.0]
robots:
  - name: sur0
    path_m:
      - [0.6, 0.7, -0.4]
      - [4.2, 0.7, -0.4]
      - [4.2, 2.6, -0.4]
      - [2.6, 2.6, -0.4]
obstacles:
  - type: cylinder
    name: OM1
    center_m: [2.0, 0.25, -0.6]
    radius_m: 0.175
    height_m: 1.2
    motion:
      type: shuttle
      to_m: [2.0, 1.9, -0.6]
      speed_mps: 0.08
  - type: cylinder
    name: OS1
    center_m: [3.2, 0.7, -0.6]
    radius_m: 0.05
    height_m: 1.2
  - type: cylinder
    name: OS2
    center_m: [4.2, 1.65, -0.6]
    radius_m: 0.05
    height_m: 1.2
disturbance:
  force_noise:
    max_n: 0.1
    correlation_time_s: 1.0
time_limit_s: 100.0
