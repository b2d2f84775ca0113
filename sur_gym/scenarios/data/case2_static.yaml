# Simulation case study 2: the case-1 path with three static obstacles.
schema: sur-scenario/1
name: case2_static
description: >-
  The case1_tracking path and disturbance with three static obstacles. S1 is a wide,
  low block (radius 0.5 m) rising from 3 m depth to 1.1 m depth under the first level
  leg: the hull (centre at 1 m depth) would hit it, and climbing about 0.2 m over it is
  much cheaper than a 0.8 m sideways detour, so it calls for vertical-plane avoidance.
  S2 (radius 0.2 m) stands on the leg from Waypoint 3 to Waypoint 4 and S3 (radius
  0.25 m) on the last leg, both as tall posts from the surface down to 3 m depth, so
  they are passed in the horizontal plane. Positions are our design after Figs. 8-9.
paper_ref: "Sect. 4.2.2, Figs. 8-9"
bounds:
  type: open_water
robots:
  - name: sur0
    path_m:
      - [0.0, 0.0, -1.0]
      - [3.5, 0.0, -1.0]
      - [4.6, 0.0, -1.28]
      - [5.7, 0.0, -1.0]
      - [7.5, 1.8, -1.0]
      - [8.9, 3.2, -0.6]
      - [10.3, 4.6, -1.0]
      - [12.5, 4.6, -1.0]
obstacles:
  - type: cylinder
    name: S1
    center_m: [2.2, 0.0, -2.05]   # spans z -3.0 .. -1.1
    radius_m: 0.5
    height_m: 1.9
  - type: cylinder
    name: S2
    center_m: [6.6, 0.9, -1.5]    # spans z -3.0 .. 0.0
    radius_m: 0.2
    height_m: 3.0
  - type: cylinder
    name: S3
    center_m: [11.4, 4.6, -1.5]
    radius_m: 0.25
    height_m: 3.0
disturbance:
  current:
    speed_mps: 0.03
    direction_rad: 1.5708
    speed_std_mps: 0.01
    direction_std_rad: 0.2
    correlation_time_s: 20.0
  force_noise:
    max_n: 0.3
    correlation_time_s: 1.0
  uncertainty:
    drag_scale: 0.1
    added_mass_scale: 0.1
    g_r_max: 0.02
    g_q_max: 0.02
time_limit_s: 150.0
