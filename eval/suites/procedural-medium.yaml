# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-medium): candidates from numpy.random.default_rng([2027, 1]) in
# 100000-499999, kept when the ideal path exists and the oracle solves all of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-medium
description: 50 frozen layouts of the 'medium' procedural generator that the privileged
  oracle solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-medium@275190
- procedural-medium@184927
- procedural-medium@382895
- procedural-medium@404516
- procedural-medium@207880
- procedural-medium@143549
- procedural-medium@138281
- procedural-medium@421377
- procedural-medium@359420
- procedural-medium@409812
- procedural-medium@133514
- procedural-medium@267297
- procedural-medium@473263
- procedural-medium@287883
- procedural-medium@400049
- procedural-medium@205982
- procedural-medium@239241
- procedural-medium@140850
- procedural-medium@296238
- procedural-medium@381408
- procedural-medium@377348
- procedural-medium@141617
- procedural-medium@320215
- procedural-medium@468452
- procedural-medium@246218
- procedural-medium@353145
- procedural-medium@189337
- procedural-medium@320665
- procedural-medium@253538
- procedural-medium@120163
- procedural-medium@217781
- procedural-medium@283223
- procedural-medium@400456
- procedural-medium@243120
- procedural-medium@217034
- procedural-medium@425579
- procedural-medium@468767
- procedural-medium@181509
- procedural-medium@225386
- procedural-medium@491301
- procedural-medium@340275
- procedural-medium@175269
- procedural-medium@380956
- procedural-medium@498334
- procedural-medium@270212
- procedural-medium@147042
- procedural-medium@472118
- procedural-medium@295148
- procedural-medium@388699
- procedural-medium@426760
rejected:
- procedural-medium@352568
- procedural-medium@334407
- procedural-medium@193310
