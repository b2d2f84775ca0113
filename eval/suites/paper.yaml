# The paper's six set-ups (sur_gym.scenarios.SHIPPED_SCENARIOS), see docs/scenarios.md.
schema: sur-suite/1
name: paper
description: >-
  The six shipped scenarios of the paper: the Table 3 pool comparison, the three
  simulation case studies (tracking, static and moving obstacles) and the two pool
  experiments.
scenarios:
  - table3
  - case1_tracking
  - case2_static
  - case3_moving
  - pool_tracking
  - pool_obstacles
