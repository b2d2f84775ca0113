# Held-out procedural layouts, frozen by their seeds (drawn once, never tuned on).
schema: sur-suite/1
name: procedural-hard
description: >-
  Ten frozen layouts of the 'hard' procedural generator (4-7 static obstacles, 2-3
  movers, current, force noise, parameter uncertainty, zig-zag 3-D paths); see
  docs/scenarios.md, Procedural scenarios.
scenarios:
  - procedural-hard@1308
  - procedural-hard@9425
  - procedural-hard@24992
  - procedural-hard@26440
  - procedural-hard@32880
  - procedural-hard@37625
  - procedural-hard@38802
  - procedural-hard@56317
  - procedural-hard@62424
  - procedural-hard@96950
