# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-medium): candidates from numpy.random.default_rng([2027, 1]) in
# 100000-499999, kept when the ideal path exists and the oracle solves one of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-medium
description: 50 frozen layouts of the 'medium' procedural generator that the privileged
  oracle solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-medium@360947
- procedural-medium@249555
- procedural-medium@251020
- procedural-medium@217419
- procedural-medium@124504
- procedural-medium@399558
- procedural-medium@251782
- procedural-medium@115863
- procedural-medium@269506
- procedural-medium@253958
- procedural-medium@114109
- procedural-medium@475734
- procedural-medium@252501
- procedural-medium@360330
- procedural-medium@368256
- procedural-medium@166260
- procedural-medium@339738
- procedural-medium@280382
- procedural-medium@210689
- procedural-medium@484236
- procedural-medium@489008
- procedural-medium@305078
- procedural-medium@383511
- procedural-medium@419739
- procedural-medium@440512
- procedural-medium@346197
- procedural-medium@301004
- procedural-medium@351815
- procedural-medium@363578
- procedural-medium@419165
- procedural-medium@439608
- procedural-medium@165351
- procedural-medium@135084
- procedural-medium@228967
- procedural-medium@458486
- procedural-medium@428602
- procedural-medium@483644
- procedural-medium@161514
- procedural-medium@140810
- procedural-medium@470890
- procedural-medium@492299
- procedural-medium@348841
- procedural-medium@435272
- procedural-medium@386901
- procedural-medium@285156
- procedural-medium@459030
- procedural-medium@357917
- procedural-medium@404822
- procedural-medium@131860
- procedural-medium@428592
rejected:
- procedural-medium@332898
- procedural-medium@137855
