# Held-out procedural layouts, frozen by their seeds (drawn once, never tuned on).
schema: sur-suite/1
name: procedural-medium
description: >-
  Ten frozen layouts of the 'medium' procedural generator (2-4 static obstacles, one
  mover, weak current, 3-D paths); see docs/scenarios.md, Procedural scenarios.
scenarios:
  - procedural-medium@5262
  - procedural-medium@10840
  - procedural-medium@11976
  - procedural-medium@42027
  - procedural-medium@57186
  - procedural-medium@75760
  - procedural-medium@82273
  - procedural-medium@87054
  - procedural-medium@87302
  - procedural-medium@98874
