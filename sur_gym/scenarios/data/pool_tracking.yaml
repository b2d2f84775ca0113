# Pool experiment: 3-D tracking with a dive to 0.5 m depth and back.
schema: sur-scenario/1
name: pool_tracking
description: >-
  Real-pool tracking experiment: a U-shaped path, from A just under the surface (hull
  top 0.15 m under it, hull centre at 0.42 m depth, the clearance convention of table3)
  along a level leg to B, diving until the hull top is at 0.5 m depth (the paper's set
  depth, read like table3's depths as the depth of the hull's top; centre at 0.77 m) on
  the way to the far corner, across at that depth to C, climbing back and level to the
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
      - [0.6, 0.6, -0.42]   # A
      - [1.6, 0.6, -0.42]   # B: start of the dive (14 deg slope)
      - [3.0, 0.6, -0.77]
      - [3.0, 2.0, -0.77]   # C: start of the climb
      - [1.6, 2.0, -0.42]
      - [0.8, 2.0, -0.42]   # target
disturbance:
  force_noise:
    max_n: 0.1
    correlation_time_s: 1.0
time_limit_s: 90.0
