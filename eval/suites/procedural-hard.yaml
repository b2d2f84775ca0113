# Held-out procedural layouts, frozen by their seeds (python -m eval.freeze
# procedural-hard): candidates from numpy.random.default_rng([2027, 2]) in
# 100000-499999, kept when the ideal path exists and the oracle solves all of the
# episode seeds 80000, 80001, 80002. Never used to tune a baseline or to select an
# agent: that is the dev set's job.
schema: sur-suite/1
name: procedural-hard
description: 50 frozen layouts of the 'hard' procedural generator that the privileged oracle
  solves (docs/scenarios.md, Procedural scenarios; docs/evaluation.md, Suites).
scenarios:
- procedural-hard@477439
- procedural-hard@339941
- procedural-hard@477079
- procedural-hard@108593
- procedural-hard@393877
- procedural-hard@429010
- procedural-hard@463168
- procedural-hard@360778
- procedural-hard@187730
- procedural-hard@484633
- procedural-hard@341541
- procedural-hard@106506
- procedural-hard@420781
- procedural-hard@363826
- procedural-hard@461067
- procedural-hard@285039
- procedural-hard@282516
- procedural-hard@364372
- procedural-hard@123404
- procedural-hard@343924
- procedural-hard@266507
- procedural-hard@279855
- procedural-hard@312737
- procedural-hard@440721
- procedural-hard@477763
- procedural-hard@277041
- procedural-hard@176114
- procedural-hard@475663
- procedural-hard@443958
- procedural-hard@182674
- procedural-hard@140962
- procedural-hard@497514
- procedural-hard@370745
- procedural-hard@151998
- procedural-hard@111311
- procedural-hard@342725
- procedural-hard@155085
- procedural-hard@374482
- procedural-hard@347637
- procedural-hard@237274
- procedural-hard@126716
- procedural-hard@101864
- procedural-hard@392025
- procedural-hard@292745
- procedural-hard@407631
- procedural-hard@455655
- procedural-hard@351771
- procedural-hard@411128
- procedural-hard@147221
- procedural-hard@129432
rejected:
- procedural-hard@170007
- procedural-hard@159432
- procedural-hard@488025
- procedural-hard@288961
- procedural-hard@225897
- procedural-hard@386003
- procedural-hard@128077
- procedural-hard@425699
- procedural-hard@427213
- procedural-hard@272354
- procedural-hard@268414
- procedural-hard@251795
- procedural-hard@489021
- procedural-hard@222995
- procedural-hard@172263
- procedural-hard@448203
- procedural-hard@473476
- procedural-hard@366126
- procedural-hard@327586
- procedural-hard@346476
- procedural-hard@345054
- procedural-hard@277246
- procedural-hard@259649
