# Variants of the Table 3 set-up, shipped as scenario files (sur_gym/scenarios/data/variants/).
schema: sur-suite/1
name: table3-variants
description: >-
  Ten variants of the table3 pool comparison: the post offset to either side of the path
  (0.20 and 0.25 m left, 0.10 m right), its radius (0.10, 0.20 m), the pool's width (1.4,
  3.0 m), the start heading (45 degrees left and right) and the layout mirrored across
  the pool's long axis (with a 0.08 m post); each with a weak current and force noise so
  that episode seeds differ. Every one is feasible (tests/test_suites.py). See docs/scenarios.md.
scenarios:
  - table3_post_left_0p20
  - table3_post_left_0p25
  - table3_post_right_0p10
  - table3_post_r0p10
  - table3_post_r0p20
  - table3_pool_1p4
  - table3_pool_3p0
  - table3_heading_left_45
  - table3_heading_right_45
  - table3_mirrored_r0p08
