"""Variants of a scenario: pure functions Scenario -> Scenario, validated by the schema.

They exist to test what a controller's success depends on. A controller without a side
preference succeeds as often on a layout as on its mirror image; one that generalises
succeeds when the obstacles stand a little to one side of where they stood.

- :func:`mirrored` reflects the whole layout across a vertical plane: a pool across its
  mid-plane normal to ``axis`` (the box maps onto itself, so everything stays inside),
  open water across the vertical plane through the start and the target of robot 0 (the
  surface maps onto itself). Obstacles, paths, starts, headings, the movers' motion and
  the current's direction are all reflected. Mirroring twice gives the scenario back.
- :func:`shifted` moves every static obstacle sideways, perpendicular to the reference
  path at the obstacle's nearest path point, by a signed offset (+: to port of the path
  direction).
- :func:`perturbed` draws a new paper-like layout from a seed: each static obstacle is
  moved along and across the path, each mover's start and end together, by bounded
  uniform offsets; a draw that the schema rejects is drawn again (up to ``tries``).
- :func:`with_current` sets the mean current (speed and world direction), keeping its
  fluctuations: the same layout in other water.
- :func:`resized_pool` moves a pool's four walls out (or in) by the same distance: the
  same layout in another pool.

The variant's name says what was done (``table3~mirror-y``, ``table3~shift+0.10``,
``table3~perturb@5``, ``table3~current0.10@90``, ``table3~pool+0.20``). An invalid
result (an obstacle pushed out of the pool or onto a start) raises
:class:`~sur_gym.scenarios.errors.ScenarioError` naming the problem.
A circling mover cannot be mirrored: its orbit would turn clockwise, which the schema
(counter-clockwise circles) cannot express; :func:`mirrored` says so.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sur_gym.scenarios import validate_scenario_dict
from sur_gym.scenarios.errors import ScenarioError
from sur_gym.scenarios.schema import (
    CircleMotion,
    LinearMotion,
    PoolBounds,
    Scenario,
    ShuttleMotion,
)

_AXES = {"x": 0, "y": 1}
_DIGITS = 9


def _validated(data: dict[str, Any], what: str) -> Scenario:
    """The variant through the schema (every cross-field rule applies)."""
    try:
        return validate_scenario_dict(data)
    except ScenarioError as exc:
        raise ScenarioError(f"{what} is not a valid scenario: {exc}", exc.errors) from None


class _Reflection:
    """Reflection across the vertical plane through ``origin`` with horizontal unit
    normal ``normal`` (x, y)."""

    def __init__(self, origin: np.ndarray, normal: np.ndarray):
        self.origin = np.array([origin[0], origin[1], 0.0])
        self.normal = np.array([normal[0], normal[1], 0.0]) / math.hypot(*normal[:2])
        # the line of the plane in the horizontal plane: reflected angles are 2 a - psi
        self.line_angle = math.atan2(self.normal[0], -self.normal[1])

    def point(self, p) -> list[float]:
        p = np.asarray(p, dtype=float)
        out = p - 2.0 * float((p - self.origin) @ self.normal) * self.normal
        # rounded to a nanometre, so that mirroring twice gives the file's numbers back
        return [round(float(v), _DIGITS) + 0.0 for v in out]

    def angle(self, psi: float) -> float:
        return round(math.remainder(2.0 * self.line_angle - psi, 2.0 * math.pi), _DIGITS) + 0.0


def mirror_plane(scenario: Scenario, axis: str = "y") -> tuple[np.ndarray, np.ndarray]:
    """Origin and horizontal unit normal of the plane :func:`mirrored` reflects across."""
    if axis not in _AXES:
        raise ValueError(f"axis must be one of {', '.join(_AXES)}, got {axis!r}")
    k = _AXES[axis]
    normal = np.zeros(2)
    normal[k] = 1.0
    if isinstance(scenario.bounds, PoolBounds):
        lo, hi = np.asarray(scenario.bounds.min_m), np.asarray(scenario.bounds.max_m)
        return 0.5 * (lo[:2] + hi[:2]), normal
    start, target = scenario.robot_start(0)[:2], scenario.target(0)[:2]
    line = target - start
    if math.hypot(*line) < 1e-9:  # start above the target: the plane normal to axis
        return start, normal
    return start, np.array([-line[1], line[0]]) / math.hypot(*line)


def mirrored(scenario: Scenario, axis: str = "y") -> Scenario:
    """The mirror image of ``scenario`` (see the module docstring for the plane)."""
    origin, normal = mirror_plane(scenario, axis)
    ref = _Reflection(origin, normal)
    data = scenario.to_dict()
    data["name"] = f"{scenario.name}~mirror-{axis}"
    for robot in data["robots"]:
        robot["path_m"] = [ref.point(p) for p in robot["path_m"]]
        if robot.get("start_m") is not None:
            robot["start_m"] = ref.point(robot["start_m"])
        if robot.get("heading_rad") is not None:
            robot["heading_rad"] = ref.angle(robot["heading_rad"])
    for k, (ob, spec) in enumerate(zip(scenario.obstacles, data["obstacles"], strict=True)):
        spec["center_m"] = ref.point(spec["center_m"])
        motion = spec.get("motion", {})
        if isinstance(ob.motion, CircleMotion):
            raise ScenarioError(
                f"obstacles[{k}] '{ob.name}': a circling mover cannot be mirrored (its "
                "orbit would turn clockwise; the schema's circles turn counter-clockwise)")
        if isinstance(ob.motion, (LinearMotion, ShuttleMotion)):
            motion["to_m"] = ref.point(motion["to_m"])
    current = data.get("disturbance", {}).get("current")
    if current is not None:
        current["direction_rad"] = ref.angle(current["direction_rad"])
    return _validated(data, f"the mirror image of '{scenario.name}'")


def _side_normal(path: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, float]:
    """Horizontal unit normal (to port of the path direction) of the path segment nearest
    to ``p`` [3] and the arc length of the nearest path point."""
    best, normal, arc, walked = math.inf, np.array([0.0, 1.0]), 0.0, 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        ab = b - a
        length = float(np.linalg.norm(ab))
        t = min(max(float((p - a) @ ab) / max(length**2, 1e-12), 0.0), 1.0)
        d = float(np.linalg.norm(p[:2] - (a + t * ab)[:2]))
        horiz = math.hypot(ab[0], ab[1])
        if d < best and horiz > 1e-9:
            best, normal, arc = d, np.array([-ab[1], ab[0]]) / horiz, walked + t * length
        walked += length
    return normal, arc


def _moved(spec: dict[str, Any], delta_xy: np.ndarray) -> None:
    spec["center_m"] = [spec["center_m"][0] + float(delta_xy[0]),
                        spec["center_m"][1] + float(delta_xy[1]), spec["center_m"][2]]


def shifted(scenario: Scenario, obstacle_offset_m: float) -> Scenario:
    """``scenario`` with every static obstacle moved ``obstacle_offset_m`` sideways (+: to
    port of the path direction of robot 0 at the obstacle's nearest path point)."""
    path = scenario.path_array(0)
    data = scenario.to_dict()
    data["name"] = f"{scenario.name}~shift{obstacle_offset_m:+.2f}"
    for ob, spec in zip(scenario.obstacles, data["obstacles"], strict=True):
        if ob.is_moving:
            continue
        normal, _ = _side_normal(path, np.asarray(ob.center_m, dtype=float))
        _moved(spec, obstacle_offset_m * normal)
    return _validated(data, f"'{scenario.name}' with obstacles shifted "
                            f"{obstacle_offset_m:+g} m")


def perturbed(scenario: Scenario, seed: int, along_m: float = 0.3, across_m: float = 0.15,
              tries: int = 50) -> Scenario:
    """A new layout like ``scenario``: every obstacle moved by uniform offsets of at most
    ``along_m`` along and ``across_m`` across the path of robot 0 (a mover's start and
    end together). Draws that the schema rejects are drawn again, at most ``tries``."""
    rng = np.random.default_rng([int(seed), 0x5EED])
    path = scenario.path_array(0)
    last: ScenarioError | None = None
    for _ in range(tries):
        data = scenario.to_dict()
        data["name"] = f"{scenario.name}~perturb@{seed}"
        for ob, spec in zip(scenario.obstacles, data["obstacles"], strict=True):
            normal, _ = _side_normal(path, np.asarray(ob.center_m, dtype=float))
            tangent = np.array([normal[1], -normal[0]])
            delta = (rng.uniform(-along_m, along_m) * tangent
                     + rng.uniform(-across_m, across_m) * normal)
            _moved(spec, delta)
            if isinstance(ob.motion, (LinearMotion, ShuttleMotion)):
                to = spec["motion"]["to_m"]
                spec["motion"]["to_m"] = [to[0] + float(delta[0]), to[1] + float(delta[1]),
                                          to[2]]
        try:
            return _validated(data, f"'{scenario.name}' perturbed with seed {seed}")
        except ScenarioError as exc:
            last = exc
    raise ScenarioError(f"no valid perturbation of '{scenario.name}' in {tries} draws "
                        f"(seed {seed}); the last: {last}")


def with_current(scenario: Scenario, speed_mps: float, direction_deg: float) -> Scenario:
    """``scenario`` with a mean current of ``speed_mps`` towards the world direction
    ``direction_deg`` (0: +x, 90: +y); its fluctuations (std, correlation time) stay."""
    data = scenario.to_dict()
    data["name"] = f"{scenario.name}~current{speed_mps:.2f}@{direction_deg:g}"
    current = data.setdefault("disturbance", {}).setdefault("current", {})
    current["speed_mps"] = float(speed_mps)
    current["direction_rad"] = round(math.radians(direction_deg), _DIGITS)
    return _validated(data, f"'{scenario.name}' with a {speed_mps:g} m/s current")


def resized_pool(scenario: Scenario, wall_offset_m: float) -> Scenario:
    """``scenario`` in a pool whose four walls stand ``wall_offset_m`` further out (-: in);
    the floor, the surface, the paths and the obstacles stay. Open water raises
    ``ValueError``; a pool too small for the layout raises ScenarioError."""
    if not isinstance(scenario.bounds, PoolBounds):
        raise ValueError(f"'{scenario.name}' is in open water: no pool to resize")
    data = scenario.to_dict()
    data["name"] = f"{scenario.name}~pool{wall_offset_m:+.2f}"
    bounds = data["bounds"]
    for k in (0, 1):
        bounds["min_m"][k] = round(bounds["min_m"][k] - wall_offset_m, _DIGITS)
        bounds["max_m"][k] = round(bounds["max_m"][k] + wall_offset_m, _DIGITS)
    return _validated(data, f"'{scenario.name}' with its walls moved {wall_offset_m:+g} m")
