# Four SURs swap corners of a square; all four diagonals meet at the centre.
schema: sur-scenario/1
name: multi_swap4
description: >-
  Position swap of four SURs in an 8 x 8 x 2.5 m pool at 1.0 m depth: the robots start
  at the corners of a 5 m square and each goes to the diagonally opposite corner
  (7.07 m), so every reference path passes through the centre of the square, where
  robots cruising at the same speed would all arrive together (after about 18 s at
  0.2 m/s). This is the standard dense-coordination test of multi-robot collision
  avoidance: every robot is a moving obstacle to three others and sees them only
  through its forward sensor. Feasible: a roundabout exists (four robots on a 1.2 m
  circle about the centre are 1.7 m apart, centre to centre), and the 2.5 m depth
  leaves room to pass over or under. A robot's target is the start of the robot
  opposite, which has left long before. Layout is our design.
paper_ref: "Sect. 6 (multi-robot coordination as future work); not from the paper"
bounds:
  type: pool
  min_m: [0.0, 0.0, -2.5]
  max_m: [8.0, 8.0, 0.0]
robots:
  - name: sur0
    path_m:
      - [1.5, 1.5, -1.0]
      - [6.5, 6.5, -1.0]
  - name: sur1
    path_m:
      - [6.5, 1.5, -1.0]
      - [1.5, 6.5, -1.0]
  - name: sur2
    path_m:
      - [6.5, 6.5, -1.0]
      - [1.5, 1.5, -1.0]
  - name: sur3
    path_m:
      - [1.5, 6.5, -1.0]
      - [6.5, 1.5, -1.0]
time_limit_s: 110.0
