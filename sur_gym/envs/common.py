"""What every face of the simulator shares: spaces, action checks, the info table and
:class:`SURTask`, the task side of the single env, the vector env and the multi-robot
core (``sur_gym.envs.multi_v0_env.MultiRobotCore``)."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from sur_gym import world as world_mod
from sur_gym.checks import whole_number
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.scenarios import scenario_source
from sur_gym.sensor import SensorConfig
from sur_gym.task import TaskConfig

ACTION_SIZE = 3
MAX_ROBOTS = 1 << 20  # robots in one world (num_envs, or worlds x robots per scene)
MAX_THREADS = 1024


def as_sensor_config(sensor: SensorConfig | dict | None) -> SensorConfig:
    """The env argument ``sensor`` (a config, a dict of its fields or None) as a config."""
    if sensor is None:
        return SensorConfig()
    if isinstance(sensor, SensorConfig):
        return sensor
    if isinstance(sensor, dict):
        fields = {k: _as_tuples(v) if k in ("directions", "mount_m") else v
                  for k, v in sensor.items()}
        try:
            return SensorConfig(**fields)
        except TypeError as err:
            raise ValueError(f"invalid sensor settings: {err}") from None
    raise TypeError(f"sensor must be a SensorConfig or a dict, got {type(sensor).__name__}")


def _as_tuples(value: Any) -> Any:
    """Lists (of lists) as tuples, as the frozen config keeps them; anything else as it
    is, for the config's checks to name."""
    if isinstance(value, (list, tuple)):
        return tuple(_as_tuples(v) for v in value)
    return value


def observation_space(n_beams: int) -> spaces.Box:
    layout = world_mod.observation_layout(n_beams)
    low = np.full(world_mod.observation_size(n_beams), -np.inf, dtype=np.float32)
    high = -low
    for name in ("previous_action", "sensor_range", "progress"):
        sl = layout[name]
        low[sl], high[sl] = (0.0 if name != "previous_action" else -1.0), 1.0
    att = layout["attitude"]
    low[att.start + 2: att.stop], high[att.start + 2: att.stop] = -1.0, 1.0
    return spaces.Box(low, high, dtype=np.float32)


def check_actions(actions: Any, n: int, single: bool = False) -> np.ndarray:
    """Validate a batch of actions: shape (n, 3), or (3,) for a single robot
    (``single``: only (3,), as Gymnasium's single-env contract has it), real numbers
    (no bools, complex or strings), all finite."""
    try:
        raw = actions if isinstance(actions, np.ndarray) else np.asarray(actions)
    except (ValueError, TypeError):  # ragged nesting
        raise ValueError(f"action is not an array of numbers: {_preview(actions)}") from None
    if raw.dtype.kind not in "fiu":  # bool, complex, str, object: no silent conversion
        raise ValueError(f"action has dtype {raw.dtype}, expected real numbers (float); "
                         f"got {_preview(actions)}")
    arr = raw.astype(np.float64, copy=False)
    if arr.shape == (ACTION_SIZE,) and n == 1:
        arr = arr.reshape(1, ACTION_SIZE)
    elif single or arr.shape != (n, ACTION_SIZE):
        expected = f"({ACTION_SIZE},)" if n == 1 else f"({n}, {ACTION_SIZE})"
        raise ValueError(f"action has shape {raw.shape}, expected {expected}")
    # a finite sum is the cheap common case; only then is the full check needed
    if not math.isfinite(arr.sum()) and not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"action contains a non-finite value {arr[tuple(bad)]!r} at index "
                         f"{tuple(int(b) for b in bad)}; actions must be finite numbers")
    return arr


def _preview(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


# ----- the info table ---------------------------------------------------------------------
class InfoSlot(NamedTuple):
    """Where one info value lives in the world: column(s) ``column`` of the World array
    ``table`` (``[n_robots, ...]``)."""

    table: str
    column: int | slice


#: info key -> its slot in the world's tables; ``reward_terms`` (the ``terms`` table)
#: becomes a dict keyed by term name. State columns follow ``sur_gym.dynamics``:
#: eta = [x, y, z, phi, theta, psi], then nu = [u, v, w, p, q, r].
INFO_TABLE: dict[str, InfoSlot] = {
    "position": InfoSlot("state", slice(0, 3)),
    "velocity": InfoSlot("state", slice(6, 12)),
    "attitude": InfoSlot("state", slice(3, 6)),
    "reward_terms": InfoSlot("terms", slice(None)),
    "cost": InfoSlot("metrics", world_mod.M_COST),
    "collision": InfoSlot("flags", world_mod.F_COLLISION),
    "reached": InfoSlot("flags", world_mod.F_REACHED),
    "time_s": InfoSlot("metrics", world_mod.M_TIME),
    "path_distance_m": InfoSlot("metrics", world_mod.M_PATH_DIST),
    "along_track_m": InfoSlot("metrics", world_mod.M_ALONG),
    "min_clearance_m": InfoSlot("metrics", world_mod.M_CLEARANCE),
    "obstacle_active": InfoSlot("flags", world_mod.F_ACTIVE),
}
_INFO_TABLES = tuple(dict.fromkeys(slot.table for slot in INFO_TABLE.values()))


def _compile_info_row(table: dict[str, InfoSlot]):
    """The row form of ``table`` as one generated method ``info_row(self, i)`` of a
    :class:`SURTask` returning a dict display, as cheap as a hand-written one (a loop
    over the table cost 1.5 us a step, a seventh of a single env's step)."""
    vector_tables = {s.table for s in table.values() if isinstance(s.column, slice)}
    scalar_tables = {s.table for s in table.values() if not isinstance(s.column, slice)}
    if vector_tables & scalar_tables:
        raise ValueError(f"info tables {sorted(vector_tables & scalar_tables)} mix vector "
                         "and scalar columns")
    lines = ["def info_row(self, i):", "    world = self.world"]
    for name in dict.fromkeys(s.table for s in table.values()):
        # scalars as Python floats and bools, as Gymnasium's single envs give them
        as_list = name in scalar_tables or name == "terms"
        lines.append(f"    {name} = world.{name}[i]{'.tolist()' if as_list else ''}")
    items = []
    for key, (name, column) in table.items():
        if name == "terms":
            value = "dict(zip(self.reward_names, terms))"
        elif isinstance(column, slice):
            value = f"{name}[{column.start}:{column.stop}].copy()"
        else:
            value = f"{name}[{column}]"
        items.append(f"{key!r}: {value}")
    lines.append("    return {" + ", ".join(items) + "}")
    scope: dict[str, Any] = {}
    exec("\n".join(lines), scope)  # the source is built above from the table alone
    info_row = scope["info_row"]
    info_row.__doc__ = ("Robot ``i``'s info: vectors as float64 arrays (copies), scalars "
                        "as Python floats and bools, ``reward_terms`` a dict term -> float.")
    return info_row


class SURTask:
    """The task side of a face: the :class:`~sur_gym.world.World`, its
    :class:`~sur_gym.task.TaskConfig`, the scenario source and the infos built from
    :data:`INFO_TABLE`. A face calls :meth:`init_task` in its constructor, ends episodes
    by ``world.outcome()`` and builds infos with :meth:`info_row` (one robot) or
    :meth:`info_arrays` (every robot, Gymnasium's vector form)."""

    #: the scenario must have exactly one robot (the multi-robot core sets False)
    single_robot = True

    def init_task(self, n_robots: int, scenario: Any, sensor: SensorConfig | dict | None,
                  params: SURParams | None, num_threads: int = 1, **task_settings: Any):
        """Build the world of ``n_robots`` robots; ``task_settings`` are the fields of
        :class:`~sur_gym.task.TaskConfig` (``dt_s``, ``reward_weights``, ...)."""
        n_robots = whole_number("number of robots", n_robots, 1, MAX_ROBOTS)
        num_threads = whole_number("num_threads", num_threads, 1, MAX_THREADS)
        self.sensor_config = as_sensor_config(sensor)
        self.params = params or DEFAULT_PARAMS
        if not isinstance(self.params, SURParams):
            raise TypeError("params must be a SURParams")
        self.task = TaskConfig(**task_settings)
        self.world = world_mod.World(n_robots, self.params, self.sensor_config, self.task,
                                     num_threads)
        self.obs_layout = world_mod.observation_layout(self.sensor_config.n_beams)
        self.source = self.check_source(scenario_source(scenario))
        self.reward_names = self.world.reward_terms

    def check_source(self, source):
        """``source``, refused when it gives a single-robot face a multi-robot scene."""
        fixed = source.scenario
        if self.single_robot and fixed is not None and len(fixed.robots) != 1:
            raise ValueError(f"scenario {fixed.name!r} has {len(fixed.robots)} robots; "
                             "SUR-Obstacles-v0 is single-robot, use sur_gym.multi_v0")
        return source

    info_row = _compile_info_row(INFO_TABLE)

    def info_arrays(self, mask: np.ndarray) -> dict[str, Any]:
        """Every robot's info as arrays over robots with Gymnasium's ``_key`` masks (all
        ``mask``); one copy of each world table, the entries are views into them."""
        copies = {name: getattr(self.world, name).copy() for name in _INFO_TABLES}
        info = {}
        for key, (name, column) in INFO_TABLE.items():
            if name == "terms":
                terms = copies[name]
                info[key] = {k: terms[:, j] for j, k in enumerate(self.reward_names)}
                info[key].update({"_" + k: mask for k in self.reward_names})
            else:
                info[key] = copies[name][:, column]
        for key in INFO_TABLE:
            info["_" + key] = mask
        return info
