"""Evaluation harness of sur-gym: metrics, batched rollouts, suites, statistics, results
files, the ``sur-eval`` command and the leaderboard report. See ``docs/evaluation.md``."""
