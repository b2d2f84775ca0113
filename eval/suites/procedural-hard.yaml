# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-hard): candidates from numpy.random.default_rng([2027, 2]) in
# 100000-499999, kept when the ideal path exists and the oracle solves one of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-hard
description: 50 frozen layouts of the 'hard' procedural generator that the privileged oracle
  solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-hard@145955
- procedural-hard@227460
- procedural-hard@125046
- procedural-hard@297359
- procedural-hard@206433
- procedural-hard@123243
- procedural-hard@173671
- procedural-hard@356316
- procedural-hard@461087
- procedural-hard@179138
- procedural-hard@242397
- procedural-hard@151507
- procedural-hard@353670
- procedural-hard@454581
- procedural-hard@164550
- procedural-hard@153396
- procedural-hard@469512
- procedural-hard@259714
- procedural-hard@308181
- procedural-hard@486455
- procedural-hard@292869
- procedural-hard@382884
- procedural-hard@218644
- procedural-hard@357311
- procedural-hard@299083
- procedural-hard@262086
- procedural-hard@248055
- procedural-hard@467001
- procedural-hard@295544
- procedural-hard@299704
- procedural-hard@396219
- procedural-hard@111712
- procedural-hard@274008
- procedural-hard@468338
- procedural-hard@108643
- procedural-hard@287258
- procedural-hard@143818
- procedural-hard@251846
- procedural-hard@243749
- procedural-hard@227111
- procedural-hard@377179
- procedural-hard@489882
- procedural-hard@289754
- procedural-hard@263915
- procedural-hard@191310
- procedural-hard@423045
- procedural-hard@462037
- procedural-hard@143182
- procedural-hard@164001
- procedural-hard@361520
rejected:
- procedural-hard@410776
- procedural-hard@130757
- procedural-hard@352618
- procedural-hard@278203
- procedural-hard@106155
- procedural-hard@286747
- procedural-hard@147287
- procedural-hard@453962
- procedural-hard@311920
- procedural-hard@359413
- procedural-hard@390641
