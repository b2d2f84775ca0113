# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-easy): candidates from numpy.random.default_rng([2027, 0]) in
# 100000-499999, kept when the ideal path exists and the oracle solves all of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-easy
description: 50 frozen layouts of the 'easy' procedural generator that the privileged oracle
  solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-easy@175474
- procedural-easy@216288
- procedural-easy@483909
- procedural-easy@168787
- procedural-easy@332668
- procedural-easy@385895
- procedural-easy@453189
- procedural-easy@167413
- procedural-easy@453522
- procedural-easy@268175
- procedural-easy@302543
- procedural-easy@484998
- procedural-easy@127349
- procedural-easy@139082
- procedural-easy@432447
- procedural-easy@499945
- procedural-easy@321222
- procedural-easy@218466
- procedural-easy@147137
- procedural-easy@465292
- procedural-easy@464749
- procedural-easy@485528
- procedural-easy@149198
- procedural-easy@300126
- procedural-easy@132668
- procedural-easy@257669
- procedural-easy@458167
- procedural-easy@189703
- procedural-easy@255114
- procedural-easy@493095
- procedural-easy@212435
- procedural-easy@251684
- procedural-easy@484960
- procedural-easy@325933
- procedural-easy@187959
- procedural-easy@254721
- procedural-easy@415861
- procedural-easy@193524
- procedural-easy@205182
- procedural-easy@100052
- procedural-easy@428766
- procedural-easy@179854
- procedural-easy@445469
- procedural-easy@124320
- procedural-easy@290319
- procedural-easy@398295
- procedural-easy@205910
- procedural-easy@395042
- procedural-easy@169819
- procedural-easy@180126
rejected:
- procedural-easy@303162
