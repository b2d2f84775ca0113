"""Scenarios: schema, the six shipped layouts, the procedural generator and the loader.

Usage::

    from sur_gym.scenarios import load_scenario, scenario_source
    s = load_scenario("table3")                  # a shipped name
    s = load_scenario("my_layout.yaml")          # a user file (.yaml, .yml or .json)
    s = load_scenario("procedural-hard@7")       # one frozen generated instance
    src = scenario_source("procedural-medium")   # a new layout at every sample(rng)
    s = load_scenario("multi_swap4")             # a shipped multi-robot layout
    s = load_scenario("procedural-multi-hard@7") # a generated multi-robot layout

Every failure (bad file, unknown name, invalid content) raises :class:`ScenarioError`.
See ``docs/scenarios.md`` and, for the multi-robot ones, ``docs/multi.md``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from sur_gym.scenarios import strict_yaml
from sur_gym.scenarios.errors import ScenarioError, validation_lines
from sur_gym.scenarios.feasibility import multi_robot_problems
from sur_gym.scenarios.levels import (
    MAX_MULTI_ROBOTS,
    MULTI_LEVELS,
    PROCEDURAL_LEVELS,
    ProceduralLevel,
)
from sur_gym.scenarios.procedural import generate_procedural
from sur_gym.scenarios.procedural_multi import generate_procedural_multi
from sur_gym.scenarios.schema import (
    MIN_WAYPOINT_SPACING_M,
    OBSTACLE_CLEARANCE_M,
    ROBOT_START_SPACING_M,
    SCHEMA_ID,
    Bounds,
    CircleMotion,
    CurrentSpec,
    CylinderObstacle,
    DisturbanceSpec,
    ForceNoiseSpec,
    LinearMotion,
    Motion,
    Obstacle,
    OpenWater,
    PoolBounds,
    RobotSpec,
    Scenario,
    ShuttleMotion,
    SphereObstacle,
    StaticMotion,
    UncertaintySpec,
    Vec3,
)

__all__ = [
    "MIN_WAYPOINT_SPACING_M",
    "OBSTACLE_CLEARANCE_M",
    "MAX_MULTI_ROBOTS",
    "MultiProceduralSource",
    "PROCEDURAL_LEVELS",
    "ROBOT_START_SPACING_M",
    "SCHEMA_ID",
    "SHIPPED_MULTI_SCENARIOS",
    "SHIPPED_SCENARIOS",
    "TABLE3_VARIANTS",
    "Bounds",
    "CircleMotion",
    "CurrentSpec",
    "CylinderObstacle",
    "DisturbanceSpec",
    "ForceNoiseSpec",
    "LinearMotion",
    "Motion",
    "Obstacle",
    "OpenWater",
    "PoolBounds",
    "ProceduralLevel",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "ScenarioSource",
    "ShuttleMotion",
    "SphereObstacle",
    "StaticMotion",
    "UncertaintySpec",
    "Vec3",
    "generate_procedural",
    "generate_procedural_multi",
    "load_scenario",
    "multi_robot_problems",
    "robots_per_episode",
    "scenario_source",
    "shipped_scenario_path",
    "validate_scenario_dict",
]

SHIPPED_SCENARIOS: tuple[str, ...] = (
    "table3",
    "case1_tracking",
    "case2_static",
    "case3_moving",
    "pool_tracking",
    "pool_obstacles",
)

#: Variants of the Table 3 set-up (post offset and size, pool width, start heading, a
#: mirrored layout; weak noise so that seeds differ), shipped in ``data/variants/``: the
#: ``table3-variants`` suite (docs/scenarios.md). Loaded by name like the shipped ones.
TABLE3_VARIANTS: tuple[str, ...] = (
    "table3_post_left_0p20",
    "table3_post_left_0p25",
    "table3_post_right_0p10",
    "table3_post_r0p10",
    "table3_post_r0p20",
    "table3_pool_1p4",
    "table3_pool_3p0",
    "table3_heading_left_45",
    "table3_heading_right_45",
    "table3_mirrored_r0p08",
)

#: Multi-robot scenarios (several SURs, each a moving obstacle to the others), shipped in
#: ``data/multi/``; see docs/multi.md. Kept apart from SHIPPED_SCENARIOS, which the
#: single-robot env and its suites cover.
SHIPPED_MULTI_SCENARIOS: tuple[str, ...] = (
    "multi_crossing",
    "multi_headon_pool",
    "multi_swap4",
)

_PROCEDURAL_MULTI_RE = re.compile(
    r"^procedural-multi(?P<n>\d+)?-(?P<level>[A-Za-z_]+)(?:@(?P<seed>.*))?$"
)
_PROCEDURAL_RE = re.compile(r"^procedural-(?P<level>[A-Za-z_]+)(?:@(?P<seed>.*))?$")
_FILE_SUFFIXES = (".yaml", ".yml", ".json")
# discriminator tags pydantic inserts into error locations; no field has these names
_UNION_TAGS = frozenset(
    {"sphere", "cylinder", "static", "linear", "shuttle", "circle", "pool", "open_water"}
)


def _syntax_help() -> str:
    return (
        f"shipped scenarios: {', '.join(SHIPPED_SCENARIOS)}; Table 3 variants: "
        f"{', '.join(TABLE3_VARIANTS)}; multi-robot: "
        f"{', '.join(SHIPPED_MULTI_SCENARIOS)}; procedural: "
        f"'procedural-<level>' or 'procedural-<level>@<seed>' with level in "
        f"{', '.join(PROCEDURAL_LEVELS)}; multi-robot procedural: "
        f"'procedural-multi[<n>]-<level>[@<seed>]'; or a path to a .yaml/.yml/.json file"
    )


def _error(prefix: str, lines: list[str]) -> ScenarioError:
    body = "\n".join(f"  - {line}" for line in lines)
    return ScenarioError(f"{prefix}: invalid scenario:\n{body}", lines)


def validate_scenario_dict(data: Any, source: str = "<dict>") -> Scenario:
    """Validate a mapping into a Scenario; every problem raises ScenarioError."""
    if not isinstance(data, Mapping):
        raise ScenarioError(
            f"{source}: a scenario must be a mapping of fields, got {type(data).__name__}"
        )
    name = data.get("name")
    prefix = f"scenario '{name}'" if isinstance(name, str) else "scenario"
    if source != "<dict>":
        prefix += f" ({source})"
    try:
        return Scenario.model_validate(dict(data))
    except ValidationError as exc:
        raise _error(prefix, validation_lines(exc, _UNION_TAGS)) from None


def shipped_scenario_path(name: str) -> Path:
    """Path of the YAML file of a shipped (single- or multi-robot) scenario."""
    if name in SHIPPED_MULTI_SCENARIOS:
        return Path(str(resources.files("sur_gym.scenarios") / "data" / "multi"
                        / f"{name}.yaml"))
    if name in TABLE3_VARIANTS:
        return Path(str(resources.files("sur_gym.scenarios") / "data" / "variants"
                        / f"{name}.yaml"))
    if name not in SHIPPED_SCENARIOS:
        raise ScenarioError(f"unknown shipped scenario '{name}'; {_syntax_help()}")
    return Path(str(resources.files("sur_gym.scenarios") / "data" / f"{name}.yaml"))


#: larger files are refused unread (the biggest shipped scenario is about 2 kB)
MAX_SCENARIO_FILE_BYTES = 10_000_000


def _load_file(path: Path) -> Scenario:
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        size = path.stat().st_size
        if size > MAX_SCENARIO_FILE_BYTES:
            raise ScenarioError(f"scenario file {path} has {size} bytes, more than "
                                f"{MAX_SCENARIO_FILE_BYTES}: not a scenario")
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {path}: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario file {path} is not UTF-8 text (byte {exc.start}: "
                            f"{exc.reason}); save it as UTF-8") from None
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            data = strict_yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"cannot parse scenario file {path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"cannot parse scenario file {path}: "
                            f"{strict_yaml.one_line(exc)}") from None
    except RecursionError:
        raise ScenarioError(f"cannot parse scenario file {path}: nested too deeply") from None
    try:
        return validate_scenario_dict(data, source=str(path))
    except RecursionError:
        raise ScenarioError(f"scenario file {path}: nested too deeply") from None


def _parse_procedural(spec: str) -> tuple[str, int | None] | None:
    m = _PROCEDURAL_RE.match(spec)
    if m is None:
        return None
    level, seed_text = m.group("level"), m.group("seed")
    if level not in PROCEDURAL_LEVELS:
        raise ScenarioError(
            f"unknown procedural level '{level}' in '{spec}': use one of "
            f"{', '.join(PROCEDURAL_LEVELS)}"
        )
    if seed_text is None:
        return level, None
    if not seed_text.isdigit():
        raise ScenarioError(
            f"bad procedural seed in '{spec}': expected 'procedural-{level}@<non-negative integer>'"
        )
    return level, int(seed_text)


def _parse_procedural_multi(spec: str) -> tuple[str, int | None, int | None] | None:
    """``procedural-multi[<n>]-<level>[@<seed>]`` -> (level, n_robots or None, seed)."""
    m = _PROCEDURAL_MULTI_RE.match(spec)
    if m is None:
        return None
    level, n_text, seed_text = m.group("level"), m.group("n"), m.group("seed")
    if level not in MULTI_LEVELS:
        raise ScenarioError(
            f"unknown procedural level '{level}' in '{spec}': use one of "
            f"{', '.join(PROCEDURAL_LEVELS)}"
        )
    n = None
    if n_text is not None:
        n = int(n_text)
        if not 2 <= n <= MAX_MULTI_ROBOTS:
            raise ScenarioError(
                f"bad robot count in '{spec}': procedural-multi<n>-{level} needs 2 <= n <= "
                f"{MAX_MULTI_ROBOTS}"
            )
    if seed_text is None:
        return level, n, None
    if not seed_text.isdigit():
        raise ScenarioError(
            f"bad procedural seed in '{spec}': expected "
            f"'procedural-multi{n_text or ''}-{level}@<non-negative integer>'"
        )
    return level, n, int(seed_text)


def load_scenario(spec: Scenario | Mapping[str, Any] | str | PathLike[str]) -> Scenario:
    """Resolve ``spec`` to one validated Scenario.

    ``spec``: a Scenario (returned as is), a dict (validated), a shipped name, a path to
    a .yaml/.yml/.json file, ``"procedural-<level>@<seed>"`` or (several robots)
    ``"procedural-multi[<n>]-<level>@<seed>"``. A procedural spec without a seed has no
    single layout: use :func:`scenario_source` for it.
    """
    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, Mapping):
        return validate_scenario_dict(spec)
    if isinstance(spec, PathLike):
        return _load_file(Path(spec))
    if not isinstance(spec, str):
        raise ScenarioError(
            f"cannot load a scenario from a {type(spec).__name__}; {_syntax_help()}"
        )
    if spec in SHIPPED_SCENARIOS or spec in SHIPPED_MULTI_SCENARIOS or spec in TABLE3_VARIANTS:
        return _load_file(shipped_scenario_path(spec))
    multi = _parse_procedural_multi(spec)
    if multi is not None:
        level, n, seed = multi
        if seed is None:
            raise ScenarioError(
                f"'{spec}' draws a new layout at every reset; use "
                f"scenario_source('{spec}') or give a seed: '{spec}@<seed>'"
            )
        return generate_procedural_multi(level, seed, n)
    proc = _parse_procedural(spec)
    if proc is not None:
        level, seed = proc
        if seed is None:
            raise ScenarioError(
                f"'{spec}' draws a new layout at every reset; use "
                f"scenario_source('{spec}') or give a seed: "
                f"'procedural-{level}@<seed>'"
            )
        return generate_procedural(level, seed)
    path = Path(spec).expanduser()
    if path.suffix.lower() in _FILE_SUFFIXES or path.is_file():
        return _load_file(path)
    raise ScenarioError(f"unknown scenario '{spec}'; {_syntax_help()}")


class ScenarioSource:
    """Where an environment gets its scenario at each reset.

    ``sample(rng)`` returns the fixed Scenario for a fixed spec, or a fresh layout drawn
    only from ``rng`` for ``"procedural-<level>"``.
    """

    def __init__(self, name: str, scenario: Scenario | None = None, level: str | None = None):
        if (scenario is None) == (level is None):
            raise ValueError("ScenarioSource needs exactly one of scenario and level")
        self.name = name
        self.level = level
        self._scenario = scenario

    @property
    def is_procedural(self) -> bool:
        return self.level is not None

    @property
    def scenario(self) -> Scenario | None:
        """The fixed scenario (None for a procedural source)."""
        return self._scenario

    def sample(self, rng: np.random.Generator) -> Scenario:
        if self._scenario is not None:
            return self._scenario
        assert self.level is not None
        return generate_procedural(self.level, rng)

    def __repr__(self) -> str:
        kind = f"procedural level={self.level!r}" if self.is_procedural else "fixed"
        return f"ScenarioSource({self.name!r}, {kind})"


class MultiProceduralSource(ScenarioSource):
    """A new multi-robot layout (:func:`generate_procedural_multi`) at every sample;
    ``n_robots`` is fixed, so an env built on it has fixed agents."""

    def __init__(self, level: str, n_robots: int | None = None):
        default = MULTI_LEVELS[level].n_robots
        self.n_robots = default if n_robots is None else int(n_robots)
        count = "" if self.n_robots == default else str(self.n_robots)
        super().__init__(f"procedural-multi{count}-{level}", level=level)

    def sample(self, rng: np.random.Generator) -> Scenario:
        assert self.level is not None
        return generate_procedural_multi(self.level, rng, self.n_robots)

    def __repr__(self) -> str:
        return f"MultiProceduralSource({self.level!r}, n_robots={self.n_robots})"


def robots_per_episode(source: ScenarioSource) -> int:
    """How many robots every scenario of ``source`` has (1 for a single-robot
    procedural source; a custom source may say with an ``n_robots`` attribute)."""
    if source.scenario is not None:
        return len(source.scenario.robots)
    return int(getattr(source, "n_robots", 1))


def scenario_source(spec: Any) -> ScenarioSource:
    """A :class:`ScenarioSource` for anything :func:`load_scenario` accepts, plus
    ``"procedural-<level>"`` and ``"procedural-multi[<n>]-<level>"`` (a new layout at
    every sample)."""
    if isinstance(spec, ScenarioSource):
        return spec
    if isinstance(spec, str):
        multi = _parse_procedural_multi(spec)
        if multi is not None and multi[2] is None:
            return MultiProceduralSource(multi[0], multi[1])
        proc = _parse_procedural(spec)
        if proc is not None and proc[1] is None:
            return ScenarioSource(f"procedural-{proc[0]}", level=proc[0])
    scenario = load_scenario(spec)
    return ScenarioSource(scenario.name, scenario=scenario)
