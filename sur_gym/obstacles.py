"""Static and moving obstacles (spheres and vertical cylinders) and the pool bounds.

Obstacles of robot i live in a row table ``[n_robots, max_obstacles, OBSTACLE_FIELDS]``
with a count per robot. Motions: static; ``linear`` from Q toward R at constant speed
(paper eq. 12), holding at R; ``shuttle`` back and forth between Q and R; ``circle``, a
horizontal orbit. Distances are to the obstacle's surface, so that the hull clearance is
``surface_distance(centre) - hull radius``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

KIND_SPHERE, KIND_CYLINDER = 0, 1
MOTION_STATIC, MOTION_LINEAR, MOTION_SHUTTLE, MOTION_CIRCLE = 0, 1, 2, 3
_MOTION_CODES = {"static": MOTION_STATIC, "linear": MOTION_LINEAR,
                 "shuttle": MOTION_SHUTTLE, "circle": MOTION_CIRCLE}

O_KIND = 0
O_RADIUS = 1  # m
O_HALF_HEIGHT = 2  # m (cylinders)
O_Q = 3  # 3 values: initial centre (point Q), m
O_R = 6  # 3 values: point R (linear/shuttle) or orbit centre (circle), m
O_MOTION = 9
O_SPEED = 10  # m/s (linear/shuttle)
O_PERIOD = 11  # s (circle)
OBSTACLE_FIELDS = 12

# bounds row [n_robots, 6]: lower corner, upper corner; +-inf where open
BOUNDS_FIELDS = 6


def pack_obstacle(obstacle) -> np.ndarray:
    """One scenario obstacle (schema object) as a table row."""
    row = np.zeros(OBSTACLE_FIELDS)
    row[O_KIND] = KIND_CYLINDER if obstacle.type == "cylinder" else KIND_SPHERE
    row[O_RADIUS] = obstacle.radius_m
    row[O_HALF_HEIGHT] = 0.5 * obstacle.height_m if obstacle.type == "cylinder" else 0.0
    row[O_Q:O_Q + 3] = obstacle.center_m
    motion = obstacle.motion
    row[O_MOTION] = _MOTION_CODES[motion.type]
    row[O_R:O_R + 3] = obstacle.center_m
    if motion.type in ("linear", "shuttle"):
        row[O_R:O_R + 3] = motion.to_m
        row[O_SPEED] = motion.speed_mps
    elif motion.type == "circle":
        row[O_R:O_R + 3] = motion.orbit_center_m
        row[O_PERIOD] = motion.period_s
    return row


def pack_bounds(bounds) -> np.ndarray:
    """Pool box, or open water bounded only by the surface z = 0."""
    if bounds.type == "pool":
        return np.concatenate([np.asarray(bounds.min_m, float), np.asarray(bounds.max_m, float)])
    return np.array([-np.inf, -np.inf, -np.inf, np.inf, np.inf, 0.0])


@numba.njit(cache=True)
def obstacle_center(row, t_s, out):
    """Centre of an obstacle at time t (s) for its motion pattern."""
    motion = int(row[O_MOTION])
    qx, qy, qz = row[O_Q], row[O_Q + 1], row[O_Q + 2]
    out[0], out[1], out[2] = qx, qy, qz
    if motion == MOTION_STATIC:
        return
    rx, ry, rz = row[O_R], row[O_R + 1], row[O_R + 2]
    if motion == MOTION_CIRCLE:
        radius = math.hypot(qx - rx, qy - ry)
        angle = math.atan2(qy - ry, qx - rx) + 2.0 * math.pi * t_s / row[O_PERIOD]
        out[0] = rx + radius * math.cos(angle)
        out[1] = ry + radius * math.sin(angle)
        return
    dx, dy, dz = rx - qx, ry - qy, rz - qz
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if length <= 0.0:
        return
    travelled = row[O_SPEED] * t_s
    if motion == MOTION_LINEAR:
        s = min(travelled, length)
    else:  # shuttle: triangle wave between Q and R
        phase = travelled % (2.0 * length)
        s = phase if phase <= length else 2.0 * length - phase
    out[0] = qx + dx * s / length
    out[1] = qy + dy * s / length
    out[2] = qz + dz * s / length


@numba.njit(cache=True, inline="always")
def surface_distance(px, py, pz, kind, cx, cy, cz, radius, half_height):
    """Distance from a point to the obstacle's surface (negative inside)."""
    if kind == KIND_SPHERE:
        return math.sqrt((px - cx) ** 2 + (py - cy) ** 2 + (pz - cz) ** 2) - radius
    dr = math.hypot(px - cx, py - cy) - radius
    dz = abs(pz - cz) - half_height
    if dr <= 0.0 and dz <= 0.0:
        return max(dr, dz)
    return math.sqrt(max(dr, 0.0) ** 2 + max(dz, 0.0) ** 2)


@numba.njit(cache=True, inline="always")
def bounds_distance(px, py, pz, bounds):
    """Distance from a point to the nearest wall, floor or surface (inf in open water)."""
    d = np.inf
    for k in range(3):
        p = px if k == 0 else (py if k == 1 else pz)
        d = min(d, p - bounds[k], bounds[3 + k] - p)
    return d


def obstacle_positions(rows: np.ndarray, t_s: float) -> np.ndarray:
    """Centres of a robot's obstacles at time t (for rendering and metrics)."""
    out = np.zeros((rows.shape[0], 3))
    for k in range(rows.shape[0]):
        obstacle_center(rows[k], float(t_s), out[k])
    return out
