# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-easy): candidates from numpy.random.default_rng([2027, 0]) in
# 100000-499999, kept when the ideal path exists and the oracle solves one of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-easy
description: 50 frozen layouts of the 'easy' procedural generator that the privileged oracle
  solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-easy@279412
- procedural-easy@490749
- procedural-easy@223660
- procedural-easy@371630
- procedural-easy@214045
- procedural-easy@320300
- procedural-easy@360454
- procedural-easy@217245
- procedural-easy@168242
- procedural-easy@359356
- procedural-easy@103574
- procedural-easy@131676
- procedural-easy@184319
- procedural-easy@445469
- procedural-easy@399834
- procedural-easy@445801
- procedural-easy@285967
- procedural-easy@265676
- procedural-easy@140725
- procedural-easy@367769
- procedural-easy@201521
- procedural-easy@377559
- procedural-easy@382281
- procedural-easy@455906
- procedural-easy@221401
- procedural-easy@247583
- procedural-easy@338355
- procedural-easy@297876
- procedural-easy@489133
- procedural-easy@103200
- procedural-easy@104994
- procedural-easy@475232
- procedural-easy@458627
- procedural-easy@119533
- procedural-easy@378310
- procedural-easy@221125
- procedural-easy@394004
- procedural-easy@386428
- procedural-easy@427380
- procedural-easy@418319
- procedural-easy@441165
- procedural-easy@243683
- procedural-easy@183494
- procedural-easy@307853
- procedural-easy@440133
- procedural-easy@450779
- procedural-easy@390729
- procedural-easy@193317
- procedural-easy@123299
- procedural-easy@362557
rejected:
- procedural-easy@314354
