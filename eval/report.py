"""The leaderboard report: Markdown, and a self-contained HTML page with figures.

Both are rendered from a :class:`eval.results.Leaderboard` (so ``sur-eval leaderboard
--from reports/leaderboard.json`` rebuilds them without re-running anything):

- per suite, a summary table (one row per policy, the columns of :mod:`eval.tables`:
  IQM [95 % CI], intervals that resample scenarios, then episodes; the best value of each
  column in bold) and one table per scenario (intervals over its episodes); policies that
  know more than their sensors (``protocol["privileged"]``: the oracle, ACO) get tables of
  their own, the privileged track, and are never ranked with the sensor-only ones;
- for ``table3``, the paper's Table 3 beside ours (Length, Time, Maximum error), with the
  geometric minimum of the maximum error (:func:`sur_gym.ideal.min_max_error_m`) and our
  maximum error against the ideal avoidance trajectory; and the same for the
  ``table3-variants`` suite;
- figures (HTML only): every policy's first trajectory of a scenario on one figure (3-D,
  top and side views, like the paper's Fig. 18) and the path error over time (Fig. 16),
  for every scenario of ``paper`` and the first :data:`PLOTS_PER_SUITE` of other suites
  (:func:`plotted_names`: the leaderboard keeps only their trajectories);
- findings (:mod:`eval.findings`): the best sensor-only policy per suite, how each
  learned agent compares with the best sensor-only baseline (stated whichever way it
  goes), the privileged track, and every sensor-only policy that reaches the target far
  more often than it stays on the path;
- the multi-robot section (:mod:`eval.multi_board`, if the leaderboard has one): per
  multi-robot suite a summary table and one table per scenario, rows sorted by success
  per agent;
- provenance: protocol, commit, versions, hardware, wall time (and where it went).

The HTML page needs nothing from outside: inline CSS, PNGs as base64 data URIs, and a
Content-Security-Policy that forbids loading anything else; a small inline script reports
an image that fails to decode on the console (the browser test checks it).
"""

from __future__ import annotations

import base64
import html
import warnings
from collections.abc import Sequence
from pathlib import Path

from eval import multi_board, plots, stats, tables
from eval.atomic import atomic_write_many
from eval.findings import ON_PATH_NOTE, findings, is_agent, is_privileged, suite_results
from eval.paper import (
    PAPER_DIGITS,
    PAPER_LABELS,
    PAPER_TABLE3,
    TABLE3_METRICS,
    TABLE3_SCENARIO,
)
from eval.results import Leaderboard, ResultsFile, TrajectoryRecord, dumps
from policies.agents import training_seeds
from sur_gym.ideal import min_max_error_m
from sur_gym.scenarios import ScenarioError, load_scenario

PLOTS_PER_SUITE = 3  # figures for the first scenarios of a suite; all of "paper"
FULLY_PLOTTED_SUITES = ("paper",)
REPORT_FILES = ("leaderboard.json", "leaderboard.md", "leaderboard.html")
VARIANTS_SUITE = "table3-variants"
PRIVILEGED_TITLE = ("Privileged track (these policies know more than their sensors tell "
                    "them: not ranked with the sensor-only policies above)")


# ----- data selection ------------------------------------------------------------------
def plotted_names(suite: str, names: Sequence[str]) -> list[str]:
    """The scenarios of ``suite`` the report draws: all of ``paper``, the first
    :data:`PLOTS_PER_SUITE` of any other."""
    return list(names) if suite in FULLY_PLOTTED_SUITES else list(names[:PLOTS_PER_SUITE])


def first_trajectory(result: ResultsFile, scenario: str) -> TrajectoryRecord | None:
    return next((t for t in result.trajectories if t.scenario == scenario), None)


def plotted_scenarios(lb: Leaderboard, suite: str) -> list[str]:
    return plotted_names(suite, lb.suites.get(suite, []))


def tracks(lb: Leaderboard, results: Sequence[ResultsFile]
           ) -> list[tuple[str | None, list[ResultsFile]]]:
    """``results`` split into the sensor-only track (title None) and the privileged one
    (empty tracks left out)."""
    sensor = [r for r in results if not is_privileged(lb, r.policy)]
    privileged = [r for r in results if is_privileged(lb, r.policy)]
    return [(title, rs) for title, rs in ((None, sensor), (PRIVILEGED_TITLE, privileged))
            if rs]


def protocol_text(lb: Leaderboard) -> str:
    p = lb.protocol
    env_id = lb.meta.settings.get("env_id")
    on_env = f" on `{env_id}`" if env_id else ""
    return (f"{tables.protocol_summary(p)}{on_env}; statistics ({p.get('n_resamples', '?')} "
            f"resamples): IQM with 95 % percentile-bootstrap intervals, over a suite "
            f"two-stage (scenarios, then episodes within each), within one scenario over "
            f"its episodes; success and on-path rates with a 95 % Wilson interval within a "
            f"scenario, over a suite the two-stage bootstrap widened to contain the pooled Wilson "
            f"interval; length, time and maximum error over successful episodes only (not "
            f"ranked in a suite's summary, where policies succeed on different "
            f"scenarios). Privileged policies "
            f"({', '.join(p.get('privileged', [])) or 'none'}) are reported on their own "
            f"track.")


def timing_text(lb: Leaderboard) -> str:
    """Where the wall time went (from ``meta.settings["timing_s"]``), or "–"."""
    t = lb.meta.settings.get("timing_s")
    if not t:
        return "–"
    jobs = ", ".join(f"{k} {v:.0f} s" for k, v in t.get("jobs_per_policy", {}).items())
    return (f"single-robot suites {t.get('single_robot', 0):.0f} s, multi-robot section "
            f"{t.get('multi_robot', 0):.0f} s, statistics {t.get('statistics', 0):.0f} s; "
            f"job time per policy (summed over its jobs, one core each): {jobs}")


def provenance_rows(lb: Leaderboard) -> list[tuple[str, str]]:
    m = lb.meta
    sha = m.commit.sha or "unknown"
    dirty = {True: " (work tree modified)", False: "", None: ""}[m.commit.dirty]
    hw = m.hardware
    wall = f"{m.wall_time_s:.0f} s" if m.wall_time_s is not None else "–"
    return [
        ("generated", m.created_utc),
        ("commit", sha + dirty),
        ("wall time", f"{wall} ({m.settings.get('workers', '?')} workers, backend "
                      f"{m.settings.get('backend', '?')})"),
        ("where the time went", timing_text(lb)),
        ("hardware", f"{hw.get('cpu_model')}, {hw.get('usable_cpus')} of "
                     f"{hw.get('cpu_count')} CPUs usable, {hw.get('memory_gib')} GiB, "
                     f"{hw.get('platform')}"),
        ("versions", ", ".join(f"{k} {v}" for k, v in m.versions.items())),
        ("agents", lb.agents_note or "–"),
    ]


TABLE3_OURS = (*TABLE3_METRICS, "max_ideal_error_m", "success")
PAPER_NOTE = ("Paper: a real pool, one run per method, under its own conditions (hull, "
              "water, tuning), its maximum error measured against its ideal trajectory "
              "(Fig. 18b), not against the straight reference. Ours: simulation, IQM "
              "[95 % CI] over the successful episodes.")


def _scene(lb: Leaderboard, scenario: str):
    """The scenario of ``scenario`` as stored in the leaderboard's results (or None)."""
    for r in lb.results:
        if scenario in r.scenes:
            try:
                return load_scenario(r.scenes[scenario])
            except ScenarioError:
                return None
    return None


def geometric_minimum_cm(lb: Leaderboard, scenario: str) -> float | None:
    """:func:`sur_gym.ideal.min_max_error_m` of a scenario of the leaderboard, in cm: no
    collision-free run's maximum error from the reference can be smaller."""
    scene = _scene(lb, scenario)
    if scene is None:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return 100.0 * min_max_error_m(scene)


def _label(lb: Leaderboard, policy: str) -> str:
    label = PAPER_LABELS.get(policy, policy)
    return f"{label} (privileged)" if is_privileged(lb, policy) else label


def table3_data(lb: Leaderboard) -> list[tuple[str, str, dict[str, str], dict[str, str]]]:
    """Rows (policy, label, ours: metric -> cell, paper: metric -> value) for table3:
    ours for :data:`TABLE3_OURS`, the paper's for its three metrics."""
    rows = []
    order = [*[p for p in PAPER_LABELS if p in lb.policies],
             *[p for p in lb.policies if p not in PAPER_LABELS]]
    for policy in order:
        agg = None
        for r in lb.results:
            if r.policy == policy and TABLE3_SCENARIO in r.per_scenario:
                agg = r.per_scenario[TABLE3_SCENARIO]
                break
        if agg is None:
            continue
        ours = {m: tables.cell(agg, m) for m in TABLE3_OURS}
        paper = {m: f"{tables.scaled(m, PAPER_TABLE3[policy][m]):.{PAPER_DIGITS[m]}f}"
                 for m in TABLE3_METRICS} if policy in PAPER_TABLE3 else {}
        rows.append((policy, _label(lb, policy), ours, paper))
    return rows


def variants_data(lb: Leaderboard) -> list[tuple[str, dict[str, str]]]:
    """Rows (label, metric -> cell) of the ``table3-variants`` suite (its aggregate over
    every variant), in the order of :func:`table3_data`."""
    rows = []
    for r in suite_results(lb, VARIANTS_SUITE):
        rows.append((_label(lb, r.policy), {m: tables.cell(r.aggregate, m)
                                            for m in TABLE3_OURS}))
    return rows


def minimum_text(lb: Leaderboard) -> str:
    """The geometric minima of the maximum error: table3 and each variant."""
    parts = []
    for name in (TABLE3_SCENARIO, *lb.suites.get(VARIANTS_SUITE, [])):
        cm = geometric_minimum_cm(lb, name)
        if cm is not None and any(name in r.scenes for r in lb.results):
            parts.append(f"{name} {cm:.1f} cm")
    if not parts:
        return ""
    return ("Geometric minimum of Max error (sur_gym.ideal.min_max_error_m: no "
            "collision-free run can stay closer to the straight reference): " +
            ", ".join(parts) + ". Max ideal error is measured against the ideal avoidance "
            "trajectory (docs/evaluation.md), as the paper's column is.")


def _table3_headers() -> list[str]:
    headers = ["method"]
    for m in TABLE3_METRICS:
        headers += [f"{tables.header(m)} ours", "paper"]
    return [*headers, f"{tables.header('max_ideal_error_m')} ours", "Success (%) ours"]


def _variant_headers() -> list[str]:
    return ["method", *(f"{tables.header(m)}" for m in TABLE3_OURS)]


# ----- Markdown -------------------------------------------------------------------------
def _md_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _md_results(results: Sequence[ResultsFile], aggs: Sequence, summary: bool = False
                ) -> list[str]:
    best = {c: tables.best_cells(aggs, c, summary) for c in tables.COLUMNS}
    rows = []
    for i, (r, agg) in enumerate(zip(results, aggs)):
        cells = [f"**{tables.cell(agg, c)}**" if i in best[c] else tables.cell(agg, c)
                 for c in tables.COLUMNS]
        rows.append([r.policy, str(agg.episodes), *cells])
    return _md_table(["policy", "episodes", *map(tables.header, tables.COLUMNS)], rows)


def _md_tracks(lb: Leaderboard, results: Sequence[ResultsFile], scenario: str | None
               ) -> list[str]:
    """One table per track of ``results``: the suite summary (``scenario`` None) or one
    scenario's."""
    lines = []
    for title, rs in tracks(lb, results):
        aggs = [r.aggregate if scenario is None else r.per_scenario[scenario] for r in rs]
        if title:
            lines += [f"{title}:", ""]
        lines += _md_results(rs, aggs, summary=scenario is None) + [""]
    return lines


def table3_rows(lb: Leaderboard) -> list[list[str]]:
    """The Table 3 comparison's cells (:func:`_table3_headers`): per method ours beside
    the paper's for every metric, then our ideal error and success; [] without table3."""
    rows = []
    for _, label, ours, paper in table3_data(lb):
        row = [label]
        for m in TABLE3_METRICS:
            row += [ours[m], paper.get(m, "–")]
        rows.append([*row, ours["max_ideal_error_m"], ours["success"]])
    return rows


def _md_table3(lb: Leaderboard) -> list[str]:
    rows = table3_rows(lb)
    if not rows:
        return []
    lines = ["## Table 3 (`table3`): ours beside the paper", "", PAPER_NOTE, ""]
    lines += _md_table(_table3_headers(), rows) + [""]
    variants = variants_data(lb)
    if variants:
        count = len(lb.suites.get(VARIANTS_SUITE, []))
        lines += [f"The same over the `{VARIANTS_SUITE}` suite ({count} variants; intervals "
                  f"resample variants, then episodes):", ""]
        lines += _md_table(_variant_headers(), [[label, *(c[m] for m in TABLE3_OURS)]
                                                for label, c in variants]) + [""]
    note = minimum_text(lb)
    return lines + ([note, ""] if note else [])


SEED_HEADERS = ["agent", "runs", "shipped seed", "selection: shipped",
                "selection: across seeds", "second set", "second set: shipped",
                "second set: across seeds"]
#: the second set of a selection.json row written before ``paper_set`` was recorded
OLD_SECOND_SET = "paper suite, seed 0"


def training_seed_rows(lb: Leaderboard) -> list[list[str]]:
    """One row per agent of the leaderboard whose folder records its training seeds
    (``selection.json``, :func:`policies.agents.training_seeds`): the shipped seed's
    success on the selection set and on its second set (``paper_set``: the paper-like
    selection layouts; in records written before it, the paper suite at seed 0), and the
    mean over seeds with its 95 % bootstrap interval over seeds. Read from the agent
    folders of this checkout when the report is rendered."""
    rows = []
    for name in lb.protocol.get("agents", []):
        record = training_seeds(name)
        if record is None:
            continue
        shipped, seeds = record
        mine = next((r for r in seeds if r["seed"] == shipped), None)
        if mine is None:
            continue
        rows.append([name, str(len(seeds)), str(shipped),
                     f"{mine['selection']['success_rate']:.2f}",
                     stats.across_seeds_text([r["selection"]["success_rate"] for r in seeds]),
                     mine.get("paper_set", OLD_SECOND_SET),
                     f"{mine['paper']['success_rate']:.2f}",
                     stats.across_seeds_text([r["paper"]["success_rate"] for r in seeds])])
    return rows


SEED_NOTE = ("Success of every training run of a shipped agent, as `python -m train.ship` "
             "measured it when choosing the shipped seed (20 `procedural-medium` selection "
             "layouts, no leaderboard layout; the second set as named, one episode each): "
             "the shipped seed beside the mean over seeds and its 95 % bootstrap interval "
             "over seeds. The tables above evaluate the shipped seed only.")


def _md_seeds(lb: Leaderboard) -> list[str]:
    rows = training_seed_rows(lb)
    if not rows:
        return []
    return ["## Training seeds", "", SEED_NOTE, "", *_md_table(SEED_HEADERS, rows), ""]


def render_markdown(lb: Leaderboard) -> str:
    lines = ["# sur-gym leaderboard", "", protocol_text(lb), "",
             "Cells: IQM [95 % CI] (success and on path: rate [95 % CI]; collisions: "
             "mean, the collision rate); bold: best in column, within a track. "
             f"{ON_PATH_NOTE} Figures are in `leaderboard.html`.", ""]
    notes = findings(lb)
    if notes:
        lines += ["## Findings", "", *[f"- {n}" for n in notes], ""]
    lines += _md_table3(lb)
    for suite, names in lb.suites.items():
        results = suite_results(lb, suite)
        if not results:
            continue
        lines += [f"## Suite `{suite}`", "",
                  "All scenarios (intervals resample scenarios, then episodes):", ""]
        lines += _md_tracks(lb, results, None)
        for name in names:
            have = [r for r in results if name in r.per_scenario]
            lines += [f"### `{name}`", ""]
            lines += _md_tracks(lb, have, name)
    lines += _md_multi(lb)
    lines += _md_seeds(lb)
    lines += ["## Provenance", ""]
    lines += _md_table(["", ""], [[k, v] for k, v in provenance_rows(lb)]) + [""]
    return "\n".join(lines)


def _multi_title(suite: str, scenario: str | None, section) -> str:
    if scenario is None:
        return "All scenarios (intervals resample scenarios, then robot-episodes):"
    return f"`{scenario}` ({section.robots.get(scenario, '?')} robots)"


def _md_multi(lb: Leaderboard) -> list[str]:
    section = multi_board.section_of(lb)
    if section is None:
        return []
    lines = ["## Multi-robot (`sur_multi_v0`)", "", multi_board.protocol_text(section), "",
             multi_board.wall_text(section), ""]
    headers = ["policy", "episodes", "agent episodes",
               *map(multi_board.header, multi_board.COLUMNS)]
    current = None
    for suite, scenario, rows in multi_board.tables_of(section):
        if suite != current:
            lines += [f"### Multi-robot suite `{suite}`", ""]
            current = suite
        title = _multi_title(suite, scenario, section)
        lines += [title if scenario is None else f"#### {title}", ""]
        best = multi_board.best_success(rows)
        body = []
        for i, r in enumerate(rows):
            cells = [multi_board.cell(r, c) for c in multi_board.COLUMNS]
            if i in best:
                cells[0] = f"**{cells[0]}**"
            name = multi_board.label(section, r.policy)
            name = f"*{name}*" if r.policy in section.agents else name
            body.append([name, str(r.episodes), str(r.agent_episodes), *cells])
        lines += _md_table(headers, body) + [""]
    return lines


# ----- HTML -----------------------------------------------------------------------------
CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:1.5em auto;
max-width:1400px;padding:0 1em;color:#222;line-height:1.35}
h1{font-size:1.6em}h2{font-size:1.3em;margin-top:1.6em;border-bottom:1px solid #ccc}
h3{font-size:1.05em;margin-top:1.2em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.86em}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right;white-space:nowrap}
th{background:#f0f3f7}td:first-child,th:first-child{text-align:left}
td.best{font-weight:bold;background:#eef8ee}td.paper{background:#fbf6e9}
.ci{color:#666;font-size:.82em;display:block}.agent{font-style:italic}
figure{margin:.5em 0 1.2em}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.85em;color:#555}.note{color:#555;font-size:.9em}
.privileged{border-left:4px solid #c9a227;padding-left:.6em}
"""

IMAGE_CHECK_JS = """
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) { ok++; }
    else { console.error("image failed to load: " + (imgs[i].alt || i)); }
  }
  document.body.setAttribute("data-images-loaded", ok + "/" + imgs.length);
});
"""

CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; "
       "script-src 'unsafe-inline'")


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in text).strip("-").lower()


def _html_cell(agg, name: str, best: bool) -> str:
    point, ci = tables.cell_parts(agg, name)
    cls = ' class="best"' if best else ""
    ci_html = f'<span class="ci">{_e(ci)}</span>' if ci else ""
    return f"<td{cls}>{_e(point)}{ci_html}</td>"


def _html_results(lb: Leaderboard, table_id: str, results: Sequence[ResultsFile],
                  aggs: Sequence, summary: bool = False) -> str:
    best = {c: tables.best_cells(aggs, c, summary) for c in tables.COLUMNS}
    head = "".join(f"<th>{_e(tables.header(c))}</th>" for c in tables.COLUMNS)
    rows = []
    for i, (r, agg) in enumerate(zip(results, aggs)):
        cls = ' class="agent"' if is_agent(lb, r.policy) else ""
        cells = "".join(_html_cell(agg, c, i in best[c]) for c in tables.COLUMNS)
        rows.append(f"<tr><td{cls}>{_e(r.policy)}</td><td>{agg.episodes}</td>{cells}</tr>")
    return (f'<table class="results" id="{_e(table_id)}"><thead><tr><th>policy</th>'
            f"<th>episodes</th>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def _html_tracks(lb: Leaderboard, table_id: str, results: Sequence[ResultsFile],
                 scenario: str | None) -> str:
    """One table per track (the privileged one marked, with ``-privileged`` ids)."""
    parts = []
    for title, rs in tracks(lb, results):
        aggs = [r.aggregate if scenario is None else r.per_scenario[scenario] for r in rs]
        table = _html_results(lb, table_id + ("-privileged" if title else ""), rs, aggs,
                              summary=scenario is None)
        parts.append(f'<div class="privileged"><p class="note">{_e(title)}</p>{table}</div>'
                     if title else table)
    return "".join(parts)


def _img(png: bytes, alt: str, caption: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{_e(alt)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def _figures(lb: Leaderboard, results: Sequence[ResultsFile], scenario: str) -> str:

    trajs = {r.policy: t for r in results if (t := first_trajectory(r, scenario))}
    scene_data = next((r.scenes[scenario] for r in results if scenario in r.scenes), None)
    if not trajs or scene_data is None:
        return '<p class="note">No trajectories recorded for this scenario.</p>'
    try:
        scene = load_scenario(scene_data)
    except ScenarioError as e:
        return f'<p class="note">Scene could not be drawn: {_e(e)}</p>'
    colours = plots.colour_map(lb.policies)
    seeds = sorted({t.seed for t in trajs.values()})
    seed_txt = ", ".join(map(str, seeds))
    traj_png = plots.png_bytes(plots.trajectory_figure(scene, trajs, colours,
                                                       f"{scenario}: trajectories"))
    err_png = plots.png_bytes(plots.error_figure(trajs, colours))
    return (_img(traj_png, f"trajectories {scenario}",
                 f"{scenario}: first episode (seed {seed_txt}) of every policy; reference "
                 f"dashed green, target star, static obstacles red, moving orange "
                 f"(track dotted).") +
            _img(err_png, f"path error {scenario}",
                 f"{scenario}: distance from the reference path over time (seed "
                 f"{seed_txt}); below: when an obstacle is within the activation radius."))


def _html_table(table_id: str, headers: Sequence[str], rows: Sequence[Sequence[str]],
                paper_columns: Sequence[int] = ()) -> str:
    def attr(k: int) -> str:
        return ' class="paper"' if k in paper_columns else ""

    head = "".join(f"<th{attr(k)}>{_e(h)}</th>" for k, h in enumerate(headers))
    body = "".join("<tr>" + "".join(f"<td{attr(k)}>{_e(c)}</td>" for k, c in enumerate(row))
                   + "</tr>" for row in rows)
    return (f'<table class="results" id="{_e(table_id)}"><thead><tr>{head}</tr></thead>'
            f"<tbody>{body}</tbody></table>")


def _html_table3(lb: Leaderboard) -> str:
    body = table3_rows(lb)
    if not body:
        return ""
    paper_columns = [2 + 2 * k for k in range(len(TABLE3_METRICS))]
    parts = ['<h2 id="table3">Table 3 (<code>table3</code>): ours beside the paper</h2>',
             f'<p class="note">{_e(PAPER_NOTE)}</p>',
             _html_table("table3-comparison", _table3_headers(), body, paper_columns)]
    variants = variants_data(lb)
    if variants:
        parts += [f'<p class="note">The same over the <code>{VARIANTS_SUITE}</code> suite '
                  f"(intervals resample variants, then episodes):</p>",
                  _html_table("table3-variants-comparison", _variant_headers(),
                              [[label, *(c[m] for m in TABLE3_OURS)]
                               for label, c in variants])]
    note = minimum_text(lb)
    if note:
        parts.append(f'<p class="note">{_e(note)}</p>')
    return "".join(parts)


def _html_multi(lb: Leaderboard) -> str:
    section = multi_board.section_of(lb)
    if section is None:
        return ""
    parts = ['<h2 id="multi">Multi-robot (<code>sur_multi_v0</code>)</h2>',
             f'<p class="note">{_e(multi_board.protocol_text(section))}</p>',
             f'<p class="note">{_e(multi_board.wall_text(section))}</p>']
    head = "".join(f"<th>{_e(multi_board.header(c))}</th>" for c in multi_board.COLUMNS)
    current = None
    for suite, scenario, rows in multi_board.tables_of(section):
        if suite != current:
            parts.append(f'<h3 id="multi-{_slug(suite)}">Multi-robot suite '
                         f"<code>{_e(suite)}</code></h3>")
            current = suite
        title = _multi_title(suite, scenario, section)
        parts.append(f'<p class="note">{_e(title)}</p>' if scenario is None
                     else f"<h4>{_e(title)}</h4>")
        best = multi_board.best_success(rows)
        body = []
        for i, r in enumerate(rows):
            cls = ' class="agent"' if r.policy in section.agents else ""
            cells = []
            for c in multi_board.COLUMNS:
                point, ci = multi_board.cell_parts(r, c)
                best_cls = ' class="best"' if c == "success" and i in best else ""
                ci_html = f'<span class="ci">{_e(ci)}</span>' if ci else ""
                cells.append(f"<td{best_cls}>{_e(point)}{ci_html}</td>")
            body.append(f"<tr><td{cls}>{_e(multi_board.label(section, r.policy))}</td>"
                        f"<td>{r.episodes}</td>"
                        f"<td>{r.agent_episodes}</td>{''.join(cells)}</tr>")
        table_id = f"multi-{_slug(suite)}" + (f"-{_slug(scenario)}" if scenario else "")
        parts.append(f'<table class="results multi" id="{_e(table_id)}"><thead><tr>'
                     f"<th>policy</th><th>episodes</th><th>agent episodes</th>{head}</tr>"
                     f"</thead><tbody>{''.join(body)}</tbody></table>")
    return "\n".join(parts)


def render_html(lb: Leaderboard, figures: bool = True) -> str:
    parts = ["<h1>sur-gym leaderboard</h1>", f'<p class="note">{_e(protocol_text(lb))}</p>',
             '<p class="note">Cells: IQM with its 95 % CI below it (success and on path: rate '
             "with its 95 % CI; collisions: mean, the collision rate); highlighted: best in "
             f"column, within a track; italic: learned agents. {_e(ON_PATH_NOTE)}</p>"]
    notes = findings(lb)
    if notes:
        parts.append("<h2>Findings</h2><ul>" + "".join(f"<li>{_e(n)}</li>" for n in notes) +
                     "</ul>")
    parts.append(_html_table3(lb))
    for suite, names in lb.suites.items():
        results = suite_results(lb, suite)
        if not results:
            continue
        parts.append(f'<h2 id="suite-{_slug(suite)}">Suite <code>{_e(suite)}</code></h2>')
        parts.append('<p class="note">All scenarios (intervals resample scenarios, then '
                     "episodes):</p>")
        parts.append(_html_tracks(lb, f"table-{_slug(suite)}", results, None))
        plotted = set(plotted_scenarios(lb, suite)) if figures else set()
        for name in names:
            have = [r for r in results if name in r.per_scenario]
            parts.append(f"<h3>{_e(name)}</h3>")
            parts.append(_html_tracks(lb, f"table-{_slug(suite)}-{_slug(name)}", have, name))
            if name in plotted:
                parts.append(_figures(lb, have, name))
    parts.append(_html_multi(lb))
    seed_rows = training_seed_rows(lb)
    if seed_rows:
        parts.append(f'<h2 id="training-seeds">Training seeds</h2><p class="note">'
                     f"{_e(SEED_NOTE)}</p>"
                     + _html_table("table-training-seeds", SEED_HEADERS, seed_rows))
    prov = "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>"
                   for k, v in provenance_rows(lb))
    parts.append(f'<h2>Provenance</h2><table id="provenance">{prov}</table>')
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>sur-gym leaderboard</title><style>{CSS}</style></head><body>"
            + "\n".join(parts) + f"<script>{IMAGE_CHECK_JS}</script></body></html>\n")


def write_reports(lb: Leaderboard, out_dir: str | Path, figures: bool = True
                  ) -> dict[str, Path]:
    """Write ``leaderboard.json``, ``.md`` and ``.html`` into ``out_dir`` as a unit: all
    three are rendered first (the figures take the time), then swapped in together, so
    an interruption leaves the old set or the new one, never a mix."""
    out = Path(out_dir)
    paths = {name: out / name for name in REPORT_FILES}
    atomic_write_many({paths["leaderboard.json"]: dumps(lb),
                       paths["leaderboard.md"]: render_markdown(lb),
                       paths["leaderboard.html"]: render_html(lb, figures)})
    return paths
