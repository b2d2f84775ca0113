# Two controlled SURs whose reference paths cross at right angles (after paper Sect. 4.2.3).
schema: sur-scenario/1
name: multi_crossing
description: >-
  Crossing encounter in open water at 1.0 m depth. In the paper's case study 3 a
  second SUR, driven along a fixed line, is the moving obstacle D1; here both SURs are
  controlled, each following its own reference path and each a moving obstacle to the
  other, seen only through its forward sensor. sur0 runs 6 m along x, sur1 6 m along
  y; the paths cross half-way, so robots cruising at the same speed arrive at the
  crossing together (at 0.2 m/s after about 15 s), each seeing the other about 45
  degrees off its bow, outside the 45-degree sensor cone, until late. After the
  crossing sur1 meets the static ball S1 (0.2 m radius) on its path. A weak current
  across sur0's path and a small disturbance force break the symmetry. Feasible: open
  water leaves room on both sides of the crossing and around S1 (each target is
  3 m off the other robot's path, so a robot that has arrived and waits there
  never blocks the other). Layout is our design.
paper_ref: "Sect. 4.2.3 (a SUR as the moving obstacle) and Sect. 6 (multi-robot future work)"
bounds:
  type: open_water
robots:
  - name: sur0
    path_m:
      - [0.0, 0.0, -1.0]
      - [6.0, 0.0, -1.0]
  - name: sur1
    path_m:
      - [3.0, -3.0, -1.0]
      - [3.0, 3.0, -1.0]
obstacles:
  - type: sphere
    name: S1
    center_m: [3.0, 1.8, -1.0]
    radius_m: 0.2
disturbance:
  current:
    speed_mps: 0.02
    direction_rad: 1.5708
    speed_std_mps: 0.005
    direction_std_rad: 0.1
    correlation_time_s: 20.0
  force_noise:
    max_n: 0.1
    correlation_time_s: 1.0
time_limit_s: 90.0
