# Single static obstacle in a small pool: the set-up behind the paper's Table 3.
schema: sur-scenario/1
name: table3
description: >-
  Straight 2.5 m desired path with one thin static post (OS1, 0.1 m diameter) standing
  on it, the comparison of Table 3 (ACO, FC, PID, SMC-APF). Interpretation: the paper
  puts the start at (0.25, 0.25, -0.15) m and the target at (2.75, 0.25, -0.15) m in a
  300 x 200 x 100 cm pool, which is impossible for the centre of a 540 mm sphere (its
  hull would cut through the wall and break the surface). We read 0.25 m and 0.15 m as
  the gaps between the hull surface and the wall and the surface, so the hull centre
  starts at (0.52, 0.52, -0.42) m, and keep the 2.5 m path length; that needs a pool
  3.54 m long (0.25 m hull clearance at both ends), 2.0 m wide and 1.0 m deep. OS1 is a
  full-depth post on the path halfway along it. Only the side away from the near wall
  (+y) leaves room for the hull to pass. No disturbance.
paper_ref: "Sect. 6, Figs. 17-18, Table 3"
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
    center_m: [1.77, 0.52, -0.5]
    radius_m: 0.05
    height_m: 1.0
time_limit_s: 60.0
