"""The results file ``sur-eval/1`` and the leaderboard file ``sur-leaderboard/1``.

Pydantic models, built from :data:`eval.metrics.METRIC_SPECS` so that the file always
holds exactly the metrics the harness computes. Files are written atomically
(:mod:`eval.atomic`) and validated on read: a malformed file raises :class:`ResultsError`
naming the file and every problem by its field path. NaN (a metric undefined for an
episode, an interval of too few values) is stored as JSON ``null``.

Layout of a results file (see ``docs/evaluation.md`` for every field)::

    {"schema": "sur-eval/1", "policy": "smc-apf", "scenario": "paper",
     "scenarios": ["table3", ...],
     "episodes": [{"scenario": "table3", "seed": 0, "seed_group": 0, "success": true, ...}],
     "aggregate": {"episodes": 10, "success_rate": 0.9, "success_ci95": [0.6, 0.98],
                   "on_path_rate": 0.8, "on_path_ci95": [0.49, 0.94],
                   "<metric>": {"mean": ..., "iqm": ..., "ci95": [lo, hi],
                                "mean_ci95": [lo, hi], "n": 9}},
     "per_scenario": {"table3": {<aggregate>}},
     "trajectories": [{"scenario": ..., "seed": ..., "time_s": [...], ...}],
     "scenes": {"table3": {<scenario file content>}},
     "meta": {"versions": {...}, "commit": {...}, "settings": {...}, "hardware": {...}}}
"""

from __future__ import annotations

import json
import math
import numbers
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    create_model,
    model_validator,
)

from eval.atomic import atomic_write
from eval.metrics import METRIC_SPECS, RATE_METRICS, aggregate_keys
from sur_gym.scenarios.errors import validation_lines

SCHEMA = "sur-eval/1"
LEADERBOARD_SCHEMA = "sur-leaderboard/1"


class ResultsError(ValueError):
    """A results or leaderboard file that cannot be read; ``errors`` lists the problems."""

    def __init__(self, message: str, errors: list[str] | None = None):
        super().__init__(message)
        self.errors = list(errors) if errors else [message]


def _nan_to_none(v: Any) -> Any:
    """A real number as a float (NaN as None); a bool or a string is refused, not read as
    a number (``"success": "yes"``, ``"time_s": "12"``)."""
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise ValueError(f"must be a number or null, got {v!r}")
    v = float(v)
    return None if math.isnan(v) else v


OptFloat = Annotated[float | None, BeforeValidator(_nan_to_none)]
Interval = tuple[OptFloat, OptFloat]


def _whole(v: Any) -> Any:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise ValueError(f"must be a whole number, got {v!r}")
    return int(v)


#: a count or an index: a whole number >= 0 (no bools, strings or 1.0)
Count = Annotated[int, BeforeValidator(_whole), Field(ge=0)]


def _in_range(low: float | None, high: float | None):
    """A metric value: a finite number in [low, high], or null (undefined)."""
    def check(v: Any) -> Any:
        v = _nan_to_none(v)
        if v is None:
            return None
        if not math.isfinite(v) or (low is not None and v < low) or (
                high is not None and v > high):
            raise ValueError(f"must be a finite number in [{'-inf' if low is None else low:g}, "
                             f"{'inf' if high is None else high:g}] or null, got {v!r}")
        return v
    return Annotated[float | None, BeforeValidator(check)]


#: allowed range of every float metric of an episode (docs/evaluation.md, Metrics);
#: a metric not listed here may be any finite number
METRIC_RANGES: dict[str, tuple[float | None, float | None]] = {
    "path_length_m": (0.0, None), "time_s": (0.0, None), "max_error_m": (0.0, None),
    "max_tracking_error_m": (0.0, None), "rms_error_m": (0.0, None),
    "max_ideal_error_m": (0.0, None), "rms_ideal_error_m": (0.0, None),
    "min_clearance_m": (None, None), "control_effort": (0.0, 1.0), "chattering": (0.0, 2.0),
    "final_distance_m": (0.0, None), "path_coverage": (0.0, 1.0),
}


class StrictModel(BaseModel):
    """A schema model that refuses unknown fields (a typo in a results file is an error)."""

    model_config = ConfigDict(extra="forbid")


class MetricSummary(StrictModel):
    """Statistics of one metric over a set of episodes; ``ci95`` is the 95 % bootstrap
    interval of the IQM, ``mean_ci95`` that of the mean, ``n`` the number of values (NaN
    excluded, and only successful episodes for the metrics aggregated over successes)."""

    mean: OptFloat
    iqm: OptFloat
    ci95: Interval
    mean_ci95: Interval
    n: Count


def _episode_type(name: str, kind: type) -> Any:
    if kind is bool:
        return StrictBool
    if kind is int:
        return Count
    return _in_range(*METRIC_RANGES.get(name, (None, None)))
# metrics added to sur-eval/1 after its first files were written: optional (null when
# absent), so that those files still validate
ADDED_METRICS = ("max_ideal_error_m", "rms_ideal_error_m", "on_path", "path_coverage")


def _metric_field(name: str, annotation: Any) -> tuple[Any, Any]:
    return (annotation | None, None) if name in ADDED_METRICS else (annotation, ...)


def _aggregate_fields() -> dict[str, tuple[Any, Any]]:
    fields = {}
    for name in METRIC_SPECS:
        if name in RATE_METRICS:
            rate, ci = aggregate_keys(name)
            fields[rate] = _metric_field(name, _in_range(0.0, 1.0))
            fields[ci] = _metric_field(name, Interval)
        else:
            fields[name] = _metric_field(name, MetricSummary)
    return fields


Aggregate = create_model(
    "Aggregate", __base__=StrictModel,
    __doc__="Aggregate over episodes: every rate (success, on path) with its 95 % interval "
            "and a MetricSummary per other metric.",
    episodes=(Count, ...),
    **_aggregate_fields(),
)

Episode = create_model(
    "Episode", __base__=StrictModel,
    __doc__="One episode: where, which seed (and seed group), and every metric.",
    scenario=(str, Field(min_length=1)),
    seed=(Count, ...),
    seed_group=(Count, 0),
    **{name: _metric_field(name, _episode_type(name, spec.kind))
       for name, spec in METRIC_SPECS.items()},
)


class TrajectoryRecord(StrictModel):
    """A (down-sampled) trajectory for figures: times (s), hull-centre positions (m,
    world frame), distance from the reference path (m), obstacle activation."""

    scenario: str
    seed: int
    time_s: list[float]
    position_m: list[tuple[float, float, float]]
    error_m: list[float]
    obstacle_active: list[bool]

    @model_validator(mode="after")
    def _same_length(self) -> TrajectoryRecord:
        n = len(self.time_s)
        for name in ("position_m", "error_m", "obstacle_active"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} entries, time_s {n}")
        return self


class Commit(StrictModel):
    sha: str | None
    dirty: bool | None


class Meta(StrictModel):
    """Provenance: package versions, git commit, settings, hardware, when and how long."""

    versions: dict[str, str | None]
    commit: Commit
    settings: dict[str, Any] = Field(default_factory=dict)
    hardware: dict[str, Any] = Field(default_factory=dict)
    created_utc: str = ""
    wall_time_s: OptFloat = None


class ResultsFile(StrictModel):
    """One policy evaluated on one scenario or one suite (``sur-eval run``)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_: Literal["sur-eval/1"] = Field(default=SCHEMA, alias="schema")
    policy: str
    scenario: str
    scenarios: list[str]
    episodes: list[Episode]
    aggregate: Aggregate
    per_scenario: dict[str, Aggregate]
    trajectories: list[TrajectoryRecord] = Field(default_factory=list)
    scenes: dict[str, dict[str, Any]] = Field(default_factory=dict)
    meta: Meta

    @model_validator(mode="after")
    def _consistent(self) -> ResultsFile:
        """The aggregates are those of the episodes (counts, success rates, every
        metric's n and mean), and each episode agrees with itself; a file edited by hand
        or written by another tool must not be believed when it contradicts itself."""
        problems = episode_problems(self.episodes)
        if not self.episodes:
            problems.append("episodes: a results file needs at least one episode")
        groups: dict[str, list[Any]] = {}
        for e in self.episodes:
            groups.setdefault(e.scenario, []).append(e)
        if sorted(self.scenarios) != sorted(groups):
            problems.append(f"scenarios: lists {self.scenarios}, the episodes are of "
                            f"{list(groups)}")
        if sorted(self.per_scenario) != sorted(groups):
            problems.append(f"per_scenario: has {list(self.per_scenario)}, the episodes are "
                            f"of {list(groups)}")
        problems += aggregate_problems("aggregate", self.aggregate, self.episodes)
        for name, agg in self.per_scenario.items():
            problems += aggregate_problems(f"per_scenario.{name}", agg, groups.get(name, []))
        if problems:
            raise ValueError("; ".join(problems))
        return self


def episode_problems(episodes: list[Any]) -> list[str]:
    """Episodes that contradict themselves: a success must have reached the target
    without a collision, and an episode on the path must be a success."""
    problems = []
    for k, e in enumerate(episodes):
        if e.success and not (e.reached and e.collisions == 0):
            problems.append(f"episodes[{k}]: success without reaching the target or with a "
                            f"collision")
        if e.on_path and not e.success:
            problems.append(f"episodes[{k}]: on_path without success")
    return problems


def _close(a: float | None, b: float | None, scale: float = 1.0) -> bool:
    """Equal up to summation order (1e-9 of ``scale``, the largest magnitude summed)."""
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-9 * max(1.0, scale)


def aggregate_problems(where: str, agg: Any, episodes: list[Any]) -> list[str]:
    """Where ``agg`` (an :data:`Aggregate`) is not the aggregate of ``episodes``: the
    episode count, the rates, and per metric the number of values and their mean
    (the intervals are random resamples, not recomputed)."""
    problems = []
    n = len(episodes)
    if agg.episodes != n:
        problems.append(f"{where}.episodes: says {agg.episodes}, there are {n}")
    for name in RATE_METRICS:
        flags = [getattr(e, name) for e in episodes]
        # None: no rate, in a file written before the metric existed
        rate = (sum(map(bool, flags)) / n if n and None not in flags else None)
        stated = getattr(agg, aggregate_keys(name)[0])
        if not _close(stated, rate):
            problems.append(f"{where}.{name}_rate: says {stated}, the episodes give {rate}")
    success = [bool(e.success) for e in episodes]
    for name, spec in METRIC_SPECS.items():
        summary = None if name in RATE_METRICS else getattr(agg, name)
        if summary is None:
            continue
        values = [getattr(e, name) for e, ok in zip(episodes, success)
                  if spec.over != "success" or ok]
        finite = [float(v) for v in values if v is not None]
        mean = math.fsum(finite) / len(finite) if finite else None
        if summary.n != len(finite):
            problems.append(f"{where}.{name}.n: says {summary.n}, the episodes have "
                            f"{len(finite)} values")
        elif not _close(summary.mean, mean, max(map(abs, finite), default=1.0)):
            problems.append(f"{where}.{name}.mean: says {summary.mean}, the episodes give "
                            f"{mean}")
        for label, interval in (("ci95", summary.ci95), ("mean_ci95", summary.mean_ci95)):
            lo, hi = interval
            if lo is not None and hi is not None and lo > hi:
                problems.append(f"{where}.{name}.{label}: [{lo}, {hi}] is reversed")
    return problems


class Leaderboard(StrictModel):
    """Every policy on every standard suite (``sur-eval leaderboard``)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_: Literal["sur-leaderboard/1"] = Field(default=LEADERBOARD_SCHEMA, alias="schema")
    protocol: dict[str, Any]
    suites: dict[str, list[str]]
    policies: list[str]
    agents_note: str = ""
    results: list[ResultsFile]
    # the multi-robot section (eval.multi_board.MultiSection as JSON, validated there)
    multi: dict[str, Any] | None = None
    meta: Meta

    def result(self, policy: str, suite: str) -> ResultsFile | None:
        for r in self.results:
            if r.policy == policy and r.scenario == suite:
                return r
        return None


def dumps(model: BaseModel) -> str:
    """The file content of a results or leaderboard model."""
    return _dump(model)


def _dump(model: BaseModel) -> str:
    # a results file is indented for people; a leaderboard (every policy on every suite,
    # several MB) is compact
    indent = None if isinstance(model, Leaderboard) else 1
    return model.model_dump_json(by_alias=True, indent=indent) + "\n"


def write_results(path: str | os.PathLike, results: ResultsFile | Leaderboard) -> Path:
    """Write a results or leaderboard file atomically; returns the path."""
    atomic_write(path, _dump(results))
    return Path(path)


def _load(path: str | os.PathLike, model: type[BaseModel], schema: str) -> Any:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ResultsError(f"{p}: cannot read the file: {e.strerror or e}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ResultsError(f"{p}: not valid JSON: line {e.lineno} column {e.colno}: "
                           f"{e.msg}") from None
    return parse(data, model, schema, str(p))


def parse(data: Any, model: type[BaseModel], schema: str, source: str = "<data>") -> Any:
    """Validate decoded JSON ``data`` as ``model`` (whose file schema id is ``schema``)."""
    if not isinstance(data, Mapping):
        raise ResultsError(f"{source}: expected a JSON object with \"schema\": \"{schema}\", "
                           f"got {type(data).__name__}")
    found = data.get("schema")
    if found != schema:
        what = "no \"schema\" key" if found is None else f"schema {found!r}"
        raise ResultsError(f"{source}: {what}; this version of sur-eval reads \"{schema}\" "
                           f"files")
    try:
        return model.model_validate(data)
    except ValidationError as e:
        lines = validation_lines(e)
        raise ResultsError(f"{source}: invalid {schema} file:\n" +
                           "\n".join(f"  - {line}" for line in lines), lines) from None


def read_results(path: str | os.PathLike) -> ResultsFile:
    """Read and validate a ``sur-eval/1`` results file (raises :class:`ResultsError`)."""
    return _load(path, ResultsFile, SCHEMA)


def read_leaderboard(path: str | os.PathLike) -> Leaderboard:
    """Read and validate a ``sur-leaderboard/1`` file (raises :class:`ResultsError`)."""
    return _load(path, Leaderboard, LEADERBOARD_SCHEMA)
