# Simulation case study 3: static S2, S3 and a second SUR (D1) crossing the path.
schema: sur-scenario/1
name: case3_moving
description: >-
  The case1_tracking path and disturbance with the static posts S2 and S3 of
  case2_static and a moving obstacle D1: another SUR (a sphere of radius 0.27 m) that
  travels in a straight line from Q (2.4, -1.2, -1.0) to R (2.4, 1.8, -1.0) at 0.1 m/s
  (paper eq. 12) and then stops at R. It crosses the first leg 2.4 m from the start at
  t = 12 s, about when a robot cruising at 0.2 m/s gets there; at that speed D1 comes
  within the 0.8 m activation radius at about 7 s, as in the paper. Q and R are our
  design after Figs. 10-11.
paper_ref: "Sect. 4.2.3, Figs. 10-11"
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
  - type: sphere
    name: D1
    center_m: [2.4, -1.2, -1.0]   # point Q
    radius_m: 0.27
    motion:
      type: linear
      to_m: [2.4, 1.8, -1.0]      # point R
      speed_mps: 0.1
  - type: cylinder
    name: S2
    center_m: [6.6, 0.9, -1.5]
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
