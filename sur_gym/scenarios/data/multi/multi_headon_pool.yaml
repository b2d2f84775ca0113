# Two SURs on reciprocal courses along the same line in a pool (head-on encounter).
schema: sur-scenario/1
name: multi_headon_pool
description: >-
  Head-on encounter in a 6 x 3 x 1.5 m pool at 0.6 m depth: sur0 runs 4.6 m along the
  pool's centre line in +x, sur1 the same line in -x, each ending where the other
  starts. Each robot sees the other dead ahead in its sensor cone, so both react, and
  the avoidance must pick sides that do not mirror into a second conflict (the
  mirror-image situation is resolved only by a consistent rule or by the small
  disturbance force that breaks the symmetry). The pool walls limit the room: side by
  side the two hulls fit with 0.86 m between them and 0.53 m to each wall (robots at
  y = 0.8 m and 2.2 m), and one over the other they fit too (hull centres at 0.35 m
  and 1.1 m depth), so a passage exists. The start of each robot is the other's
  target: it is free by the time the other arrives. Pool size and layout are our
  design, in the spirit of the pool experiments of Sect. 5.
paper_ref: "Sect. 5 (pool experiments) and Sect. 6 (multi-robot future work)"
bounds:
  type: pool
  min_m: [0.0, 0.0, -1.5]
  max_m: [6.0, 3.0, 0.0]
robots:
  - name: sur0
    path_m:
      - [0.7, 1.5, -0.6]
      - [5.3, 1.5, -0.6]
  - name: sur1
    path_m:
      - [5.3, 1.5, -0.6]
      - [0.7, 1.5, -0.6]
disturbance:
  force_noise:
    max_n: 0.1
    correlation_time_s: 1.0
time_limit_s: 80.0
