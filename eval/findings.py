"""The leaderboard's findings: plain sentences read off a :class:`eval.results.Leaderboard`
(the best sensor-only policy per suite, each learned agent against the best sensor-only
baseline, the privileged track, the policies that reach the target far more often than
they stay on the path, and the multi-robot section's own), which :mod:`eval.report`
renders into the Markdown and HTML pages; and the readers of a leaderboard both use."""

from __future__ import annotations

from eval import multi_board, tables
from eval.metrics import ON_PATH_MIN_COVERAGE
from eval.results import Leaderboard, ResultsFile

#: a sensor-only policy whose on-path rate is this far below its success rate is named
#: in the findings
ON_PATH_GAP = 0.20
#: a suite of at most this many scenarios gets its gaps named per scenario as well (a
#: many-layout suite, of one or two episodes a layout, its summary alone)
ON_PATH_SCENARIOS_MAX = 10
ON_PATH_RULE = (f"a success that passed within R_s of at least {ON_PATH_MIN_COVERAGE:.0%} of "
                f"the path's free stretches, those at least R_s from every obstacle")
ON_PATH_NOTE = f"On path: {ON_PATH_RULE}."


def suite_results(lb: Leaderboard, suite: str) -> list[ResultsFile]:
    """The results of ``suite``, in the leaderboard's policy order."""
    return [r for p in lb.policies if (r := lb.result(p, suite)) is not None]


def is_agent(lb: Leaderboard, policy: str) -> bool:
    return policy in lb.protocol.get("agents", [])


def is_privileged(lb: Leaderboard, policy: str) -> bool:
    return policy in lb.protocol.get("privileged", [])


def _pct(agg, name: str = "success") -> str:
    point, ci = tables.cell_parts(agg, name)
    return f"{point} % {ci}".strip()


def on_path_findings(lb: Leaderboard, suite: str) -> list[str]:
    """One sentence per sensor-only policy of ``suite`` whose on-path rate lies at least
    :data:`ON_PATH_GAP` below its success rate, over the suite or (in a suite of at most
    :data:`ON_PATH_SCENARIOS_MAX` scenarios) on one of its scenarios: ``success`` does not
    ask whether the path was followed, and a policy can shortcut to the target."""
    def gap(agg) -> bool:  # False without an on-path rate (a file from before it)
        return (agg.on_path_rate is not None and agg.success_rate is not None
                and agg.success_rate - agg.on_path_rate >= ON_PATH_GAP - 1e-9)

    names = lb.suites.get(suite, [])
    by_scenario = 1 < len(names) <= ON_PATH_SCENARIOS_MAX
    out = []
    for r in suite_results(lb, suite):
        if is_privileged(lb, r.policy):
            continue
        flagged = [(name, r.per_scenario[name]) for name in (names if by_scenario else ())
                   if name in r.per_scenario and gap(r.per_scenario[name])]
        scenarios = [f"{name} {tables.format_value('success', agg.success_rate)} → "
                     f"{tables.format_value('on_path', agg.on_path_rate)} %"
                     for name, agg in flagged]
        if gap(r.aggregate):
            text = (f"{suite}: {r.policy} reaches the target in {_pct(r.aggregate)} of "
                    f"episodes but stays on the path in only "
                    f"{_pct(r.aggregate, 'on_path')}")
        elif scenarios:
            text = (f"{suite}: {r.policy} reaches the target far more often than it stays "
                    f"on the path on some scenarios")
        else:
            continue
        if scenarios:
            text += f"; by scenario (success → on path): {', '.join(scenarios)}"
        out.append(f"{text} (on path: {ON_PATH_RULE}).")
    return out


def findings(lb: Leaderboard) -> list[str]:
    """Plain sentences: the best sensor-only success rate per suite; each agent against
    the best sensor-only baseline; the privileged track's success rates; the sensor-only
    policies that leave the path (:func:`on_path_findings`)."""
    out = []
    for suite in lb.suites:
        rated = [r for r in suite_results(lb, suite) if r.aggregate.success_rate is not None]
        sensor = [r for r in rated if not is_privileged(lb, r.policy)]
        if sensor:
            best = max(sensor, key=lambda r: r.aggregate.success_rate)
            out.append(f"{suite}: highest success rate (sensor-only) {best.policy} "
                       f"({_pct(best.aggregate)}).")
        baselines = [r for r in sensor if not is_agent(lb, r.policy)]
        if baselines:
            top = max(baselines, key=lambda r: r.aggregate.success_rate)
            for r in sensor:
                if not is_agent(lb, r.policy):
                    continue
                verdict = tables.beat_verdict(r.aggregate, top.aggregate)
                out.append(f"{suite}: agent {r.policy} {verdict} the best baseline "
                           f"{top.policy}: success {_pct(r.aggregate)} vs "
                           f"{_pct(top.aggregate)}.")
        privileged = [r for r in rated if is_privileged(lb, r.policy)]
        if privileged:
            rates = ", ".join(f"{r.policy} {_pct(r.aggregate)}" for r in privileged)
            out.append(f"{suite}: privileged track (not ranked with the above): {rates}.")
        out += on_path_findings(lb, suite)
    section = multi_board.section_of(lb)
    if section is not None:
        out += multi_board.findings(section)
    return out
