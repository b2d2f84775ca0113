# Held-out procedural layouts, frozen by their seeds (drawn once, never tuned on).
schema: sur-suite/1
name: procedural-easy
description: >-
  Ten frozen layouts of the 'easy' procedural generator (1-2 static obstacles, no
  movers, no current); see docs/scenarios.md, Procedural scenarios.
scenarios:
  - procedural-easy@7005
  - procedural-easy@7472
  - procedural-easy@10206
  - procedural-easy@19658
  - procedural-easy@25495
  - procedural-easy@61564
  - procedural-easy@66442
  - procedural-easy@70986
  - procedural-easy@75174
  - procedural-easy@93710
