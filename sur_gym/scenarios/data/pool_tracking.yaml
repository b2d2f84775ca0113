# Pool experiment: 3-D tracking with a dive to 0.5 m depth and back.
schema: sur-scenario/1
name: pool_tracking
description: >-
  Real-pool tracking experiment: a U-shaped 6.0 m path, from A just under the surface
  (hull centre at 0.32 m depth) along a level leg to B, diving to 0.5 m depth (the
  paper's set depth, read as the depth of the hull centre) on the way to the far
  corner, across at 0.5 m depth to C, climbing back to 0.32 m depth and level to the
  target. About 34 s at 0.18 m/s. The paper does not give the pool size or the
  coordinates; we chose a 4 x 3 x 1.2 m pool and this layout after Figs. 12-13. A
  small bounded force noise (0.1 N) stands in for the pool's waves.
paper_ref: "Sect. 5.2, Figs. 12-13"
bounds:
  type: pool
  min_m: [0.0, 0.0, -1.2]
  max_m: [4.0, 3.0, 0.0]
robots:
  - name: sur0
    path_m:
      - [0.6, 0.6, -0.32]   # A
      - [1.6, 0.6, -0.32]   # B: start of the dive
      - [3.0, 0.6, -0.5]
      - [3.0, 2.0, -0.5]    # C: start of the climb
      - [1.6, 2.0, -0.32]
      - [0.8, 2.0, -0.32]   # target
disturbance:
  force_noise:
    max_n: 0.1
    correlation_time_s: 1.0
time_limit_s: 90.0
