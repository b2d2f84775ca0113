# Simulation case study 1: 3-D waypoint tracking under disturbance, no obstacles.
schema: sur-scenario/1
name: case1_tracking
description: >-
  3-D reference path through Waypoints 1-6 in open water, no obstacles, disturbance on.
  After a 3.5 m level leg at 1 m depth the path dives from Waypoint 1 to Waypoint 2
  (0.28 m lower) and climbs back at Waypoint 3, turns 45 degrees to port towards
  Waypoint 4, climbs to 0.6 m depth at Waypoint 5 and dives back to 1 m at Waypoint 6,
  then runs level to the target: 14.6 m in total, every slope at most 0.26 (about 14.3
  degrees). The paper shows the path only as a figure; the coordinates are our design.
  Disturbance: a 0.03 m/s Gauss-Markov cross current (towards +y), force noise up to
  0.3 N, 10 % drag and added-mass spread and small g_r, g_q bounds.
paper_ref: "Sect. 4.2.1, Figs. 6-7"
bounds:
  type: open_water
robots:
  - name: sur0
    path_m:
      - [0.0, 0.0, -1.0]    # start
      - [3.5, 0.0, -1.0]    # Waypoint 1
      - [4.6, 0.0, -1.28]   # Waypoint 2 (bottom of the dive)
      - [5.7, 0.0, -1.0]    # Waypoint 3
      - [7.5, 1.8, -1.0]    # Waypoint 4
      - [8.9, 3.2, -0.6]    # Waypoint 5 (top of the climb)
      - [10.3, 4.6, -1.0]   # Waypoint 6
      - [12.5, 4.6, -1.0]   # target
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
