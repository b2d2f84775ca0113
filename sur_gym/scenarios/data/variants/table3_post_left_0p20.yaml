# OS1 0.20 m to the left (+y) of the path: both sides pass, the right one (0.13 m to spare) beside the wall.
schema: sur-scenario/1
name: table3_post_left_0p20
description: 'A variant of table3 (docs/scenarios.md, table3-variants): the same pool, path and post
  unless stated, with a weak disturbance (current 0.01 m/s in a random direction, force noise
  up to 0.05 N) so that episode seeds differ. OS1 0.20 m to the left (+y) of the path: both
  sides pass, the right one (0.13 m to spare) beside the wall.'
paper_ref: Sect. 6, Table 3 (variant)
bounds:
  type: pool
  min_m: [0.0, 0.0, -1.0]
  max_m: [3.54, 2.0, 0.0]
robots:
- name: sur0
  path_m:
  - [0.52, 0.52, -0.42]
  - [3.02, 0.52, -0.42]
obstacles:
- type: cylinder
  name: OS1
  center_m: [1.77, 0.72, -0.5]
  radius_m: 0.05
  height_m: 1.0
time_limit_s: 60.0
disturbance:
  current: {speed_mps: 0.01, direction_rad: 0.0, speed_std_mps: 0.005, direction_std_rad: 3.14,
    correlation_time_s: 20.0}
  force_noise: {max_n: 0.05, correlation_time_s: 1.0}
