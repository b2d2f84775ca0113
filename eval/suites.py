"""Evaluation suites: named, frozen lists of scenarios, stored as YAML in ``eval/suites/``.

A suite file (``schema: sur-suite/1``)::

    schema: sur-suite/1
    name: procedural-easy
    description: Fifty frozen layouts of the easy generator.
    scenarios:                       # shipped names, procedural-<level>@<seed>, or files
      - procedural-easy@123456
      - my_layouts/tank.yaml         # relative to the suite file
    episode_seed: 90000              # optional: the first episode seed unless told
    rejected: [procedural-easy@4242] # optional: drawn, left out (eval/freeze.py), not loaded

Loading validates the file (unknown keys, types, an empty or duplicated list) and then
every scenario in it (:func:`sur_gym.scenarios.load_scenario`): all problems are reported
together in one :class:`SuiteError`. :func:`resolve` turns what ``--scenario`` receives
(a suite name, a suite file, a scenario name or a scenario file) into a :class:`Suite`;
a standard suite's name wins over a scenario of the same spelling (``procedural-easy``
is the frozen suite, not the generator's stream of new layouts).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from eval.results import validation_lines
from sur_gym.scenarios import ScenarioError, load_scenario

SUITE_SCHEMA = "sur-suite/1"
SUITES_DIR = Path(__file__).with_name("suites")
#: the leaderboard's suites; the dev set (``dev``) is for tuning and model selection only
STANDARD_SUITES = ("paper", "table3-variants", "procedural-easy", "procedural-medium",
                   "procedural-hard")
DEV_SUITE = "dev"
#: the dev set's layout seeds (every level) and its first episode seed: the dev suite
#: (eval/freeze.py) and the baselines' tuning (eval/tune_baselines.py) draw from them only
DEV_LAYOUT_SEEDS = range(500_000, 500_200)
DEV_EPISODE_SEED = 90_000
_FILE_SUFFIXES = (".yaml", ".yml", ".json")


class SuiteError(ValueError):
    """An invalid, unreadable or unknown suite or scenario spec."""

    def __init__(self, message: str, errors: list[str] | None = None):
        super().__init__(message)
        self.errors = list(errors) if errors else [message]


class SuiteFile(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_: Literal["sur-suite/1"] = Field(alias="schema")
    name: str = Field(min_length=1)
    description: str = ""
    scenarios: list[str] = Field(min_length=1)
    #: the first episode seed runs on this suite use unless told (the dev set: 90000)
    episode_seed: int | None = Field(default=None, ge=0)
    #: layouts drawn for the suite but left out because the oracle did not solve them
    #: (eval/freeze.py); recorded, never loaded
    rejected: list[str] = Field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class Suite:
    """A resolved suite: ``specs`` are what ``gym.make(scenario=...)`` takes (names, or
    absolute file paths), ``names`` the scenarios' own names (the keys of results)."""

    name: str
    specs: tuple[str, ...]
    names: tuple[str, ...]
    description: str = ""
    source: str = ""
    is_suite: bool = True
    episode_seed: int | None = None  # the suite's own first episode seed, if it has one
    rejected: tuple[str, ...] = ()


def available_suites() -> list[str]:
    """Names of the suites shipped in ``eval/suites/``."""
    return sorted(p.stem for p in SUITES_DIR.glob("*.yaml"))


def _read_yaml(path: Path) -> object:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SuiteError(f"{path}: cannot read the file: {e.strerror or e}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise SuiteError(f"{path}: not valid YAML/JSON: {e}") from None


def _is_suite_data(data: object) -> bool:
    return isinstance(data, dict) and data.get("schema") == SUITE_SCHEMA


def _scenario_spec(entry: str, base: Path) -> str:
    """A suite entry as gym.make takes it: files become absolute paths."""
    if entry.lower().endswith(_FILE_SUFFIXES):
        p = Path(entry)
        return str(p if p.is_absolute() else (base / p).resolve())
    return entry


def suite_from_data(data: object, source: str, base: Path) -> Suite:
    """Validate suite content (decoded YAML) and every scenario it names."""
    label = f"suite file {source}"
    try:
        sf = SuiteFile.model_validate(data)
    except ValidationError as e:
        lines = validation_lines(e)
        raise SuiteError(f"{label}: invalid {SUITE_SCHEMA} file:\n" +
                         "\n".join(f"  - {x}" for x in lines), lines) from None
    problems, specs, names, seen = [], [], [], {}
    for k, entry in enumerate(sf.scenarios):
        spec = _scenario_spec(entry, base)
        try:
            scen = load_scenario(spec)
        except ScenarioError as e:
            problems.append(f"scenarios[{k}] ({entry}): " + str(e).replace("\n", "\n    "))
            continue
        if scen.name in seen:
            problems.append(f"scenarios[{k}] ({entry}): scenario name {scen.name!r} is also "
                            f"scenarios[{seen[scen.name]}]; names must be unique in a suite")
            continue
        seen[scen.name] = k
        specs.append(spec)
        names.append(scen.name)
    if problems:
        raise SuiteError(f"suite {sf.name!r} ({source}): invalid scenarios:\n" +
                         "\n".join(f"  - {x}" for x in problems), problems)
    return Suite(sf.name, tuple(specs), tuple(names), sf.description, source,
                 episode_seed=sf.episode_seed, rejected=tuple(sf.rejected))


def load_suite(name_or_path: str | os.PathLike) -> Suite:
    """A shipped suite by name, or a suite file (``schema: sur-suite/1``)."""
    text = str(name_or_path)
    path = SUITES_DIR / f"{text}.yaml" if text in available_suites() else Path(text)
    if not path.is_file():
        raise SuiteError(f"unknown suite {text!r}; shipped suites: "
                         f"{', '.join(available_suites())}, or a path to a suite file")
    data = _read_yaml(path)
    if not _is_suite_data(data):
        raise SuiteError(f"{path}: not a suite file (needs \"schema: {SUITE_SCHEMA}\")")
    return suite_from_data(data, str(path), path.parent)


def resolve(spec: str | os.PathLike) -> Suite:
    """What ``--scenario`` accepts: a shipped suite name, a suite file, a scenario name
    (shipped or ``procedural-<level>[@<seed>]``) or a scenario file."""
    text = str(spec)
    if text in available_suites():
        return load_suite(text)
    path = Path(text)
    if path.is_file() and _is_suite_data(_read_yaml(path)):
        return load_suite(path)
    scenario_spec = str(path.resolve()) if path.is_file() else text
    try:
        scen = load_scenario(scenario_spec)
    except ScenarioError as e:
        raise SuiteError(f"{e}\n(or a suite: {', '.join(available_suites())}, or a path to "
                         f"a suite file)", e.errors) from None
    return Suite(text, (scenario_spec,), (scen.name,), scen.description, text,
                 is_suite=False)
