"""Forward ultrasonic range sensor (JSN-SR04T class, paper Sect. 2.2).

Each beam is a cone with its apex at the mount point on the hull and its axis fixed in
the body frame. A reading is the distance to the nearest echo inside the cone (obstacles,
other robots, pool walls, floor and the water surface), then quantised to the resolution,
with Gaussian noise and random dropouts. Echoes closer than the blind zone are lost
(the next echo beyond it is reported), echoes beyond the maximum range are not detected;
a missing echo reads as ``max_range_m``. The
sensor samples at ``rate_hz`` and holds its last reading between samples. The reading
model (:func:`sample_due`, :func:`read_beam`, :func:`next_sample_time`) is numba code the
world kernel inlines, as it calls :func:`true_range` for the geometry.

Geometry: for a sphere the nearest point inside the cone is exact (along the centre
direction when it lies in the cone, else on the cone's boundary ray nearest to it). A
vertical cylinder is treated as the sphere of its radius centred on its axis at the height
where the beam axis passes it: exact for a level beam, an approximation for pitched
beams; a beam passing over (under) the cylinder sees the nearest point of its top
(bottom) rim. Obstacles scatter diffusely (any part inside the
cone echoes); smooth planes (pool walls, floor, the water surface) reflect specularly and
echo only when their normal lies inside the cone, at the perpendicular distance, so a
level beam near the surface does not see the surface at grazing incidence.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numba
import numpy as np

from sur_gym.checks import FieldChecks, is_real
from sur_gym.obstacles import KIND_SPHERE, O_HALF_HEIGHT, O_KIND, O_RADIUS
from sur_gym.parameters import HULL_RADIUS_M

# The settings' allowed ranges (docs/robustness.md). The JSN-SR04T reaches 4.5 m at
# 10 Hz; the bounds leave room for other sonars, not for settings that break the model.
MAX_BEAMS = 64
MAX_MOUNT_OFFSET_M = 1.0  # per axis from the hull centre (the hull radius is 0.27 m)
MAX_RANGE_M = 100.0
MAX_RESOLUTION_M = 1.0
MAX_NOISE_STD_M = 10.0
MAX_RATE_HZ = 1000.0  # the sample clock steps by 1 / rate_hz: inf would never advance it


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """Ultrasonic sensor set; the default is the paper's single forward sensor."""

    directions: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0),)  # body frame
    mount_m: tuple[float, float, float] = (HULL_RADIUS_M, 0.0, 0.0)  # body frame
    cone_angle_rad: float = math.radians(45.0)  # full angle, "under 50 degrees"
    min_range_m: float = 0.20  # blind zone of the transducer
    max_range_m: float = 4.5
    resolution_m: float = 0.005
    noise_std_m: float = 0.005
    dropout_probability: float = 0.02
    rate_hz: float = 10.0

    def __post_init__(self):
        checks = FieldChecks()
        vector = (list, tuple, np.ndarray)
        directions = self.directions if isinstance(self.directions, vector) else ()
        if not 1 <= len(directions) <= MAX_BEAMS:
            checks.add(f"directions: 1 to {MAX_BEAMS} beams, got {self.directions!r}")
        for k, d in enumerate(directions):
            if not (isinstance(d, vector) and len(d) == 3 and all(map(is_real, d))
                    and all(math.isfinite(x) for x in d) and math.hypot(*d) >= 1e-9):
                checks.add(f"directions[{k}]: must be a finite non-zero 3-vector, got {d!r}")
        mount = self.mount_m if isinstance(self.mount_m, vector) else ()
        if len(mount) != 3:
            checks.add(f"mount_m: must be a 3-vector, got {self.mount_m!r}")
        for axis, x in zip("xyz", mount):
            checks.number(f"mount_m.{axis}", x, -MAX_MOUNT_OFFSET_M, MAX_MOUNT_OFFSET_M,
                          unit="m")
        checks.number("cone_angle_rad", self.cone_angle_rad, 0.0, math.pi, low_open=True,
                      high_open=True, unit="rad")
        max_range = checks.number("max_range_m", self.max_range_m, 0.0, MAX_RANGE_M,
                                  low_open=True, unit="m")
        min_range = checks.number("min_range_m", self.min_range_m, 0.0, MAX_RANGE_M,
                                  high_open=True, unit="m")
        if min_range >= max_range:  # (False when either is NaN: already reported)
            checks.add(f"min_range_m: the blind zone {min_range:g} m must end before "
                       f"max_range_m {max_range:g} m")
        checks.number("resolution_m", self.resolution_m, 0.0, MAX_RESOLUTION_M, unit="m")
        checks.number("noise_std_m", self.noise_std_m, 0.0, MAX_NOISE_STD_M, unit="m")
        checks.number("dropout_probability", self.dropout_probability, 0.0, 1.0)
        checks.number("rate_hz", self.rate_hz, 0.0, MAX_RATE_HZ, low_open=True, unit="Hz")
        checks.raise_if_any("SensorConfig")

    @property
    def n_beams(self) -> int:
        return len(self.directions)

    def unit_directions(self) -> np.ndarray:
        d = np.asarray(self.directions, dtype=float)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def packed(self) -> np.ndarray:
        """Scalar settings for the kernel: half angle, min, max, resolution, noise,
        dropout, period, mount x, y, z."""
        return np.array([0.5 * self.cone_angle_rad, self.min_range_m, self.max_range_m,
                         self.resolution_m, self.noise_std_m, self.dropout_probability,
                         1.0 / self.rate_hz, *self.mount_m])


SP_HALF_ANGLE, SP_MIN, SP_MAX, SP_RES, SP_NOISE, SP_DROPOUT, SP_PERIOD, SP_MOUNT = range(8)


@numba.njit(cache=True, inline="always")
def sphere_range(ax, ay, az, bx, by, bz, cos_half, half, cx, cy, cz, radius):
    """Distance from apex a along unit axis b to the nearest point of a sphere inside the
    cone of half angle ``half``; inf if the sphere misses the cone."""
    dx, dy, dz = cx - ax, cy - ay, cz - az
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist <= radius:
        return 0.0
    cos_alpha = (dx * bx + dy * by + dz * bz) / dist
    if cos_alpha >= cos_half:
        return dist - radius
    alpha = math.acos(min(1.0, max(-1.0, cos_alpha)))
    gamma = alpha - half  # angle between the nearest boundary ray and the centre direction
    sin_g = math.sin(gamma)
    if gamma >= 0.5 * math.pi or dist * sin_g > radius:
        return np.inf
    return dist * math.cos(gamma) - math.sqrt(radius * radius - (dist * sin_g) ** 2)


@numba.njit(cache=True, inline="always")
def plane_range(h, cos_alpha, cos_half):
    """Echo of a smooth plane (wall, floor, water surface) at perpendicular distance h:
    specular, so it returns only when the plane's normal lies inside the cone (angle
    alpha between the axis and the direction toward the plane at most the half angle)."""
    if h <= 0.0:
        return 0.0
    return h if cos_alpha >= cos_half else np.inf


@numba.njit(cache=True)
def true_range(ax, ay, az, bx, by, bz, half, min_range, obstacles, centers, n_obs, peers,
               n_peers, hull_radius, bounds):
    """Nearest echo at or beyond ``min_range`` in one cone: obstacles (rows + current
    centres), peer robots (spheres of the hull radius, positions [n_peers, 3]) and the
    bounding planes. Echoes inside the blind zone are lost in the transducer's ringing;
    a farther echo behind them is still received."""
    cos_half = math.cos(half)
    best = np.inf
    for k in range(n_obs):
        row = obstacles[k]
        cx, cy, cz = centers[k, 0], centers[k, 1], centers[k, 2]
        radius = row[O_RADIUS]
        if int(row[O_KIND]) != KIND_SPHERE:
            # the cylinder's axis point at the beam axis height ...
            horiz = math.hypot(cx - ax, cy - ay)
            bh = math.hypot(bx, by)
            zc = az + (bz / bh) * horiz if bh > 1e-9 else az
            hh = row[O_HALF_HEIGHT]
            if cz - hh <= zc <= cz + hh:
                cz = zc
            else:
                # ... or, when the beam passes over (under) it, the nearest point of its
                # top (bottom) rim: a mound must not echo above its own top
                cz = cz + hh if zc > cz + hh else cz - hh
                if horiz > radius:
                    cx += radius * (ax - cx) / horiz
                    cy += radius * (ay - cy) / horiz
                    radius = 1e-3
        r = sphere_range(ax, ay, az, bx, by, bz, cos_half, half, cx, cy, cz, radius)
        if min_range <= r < best:
            best = r
    for j in range(n_peers):
        r = sphere_range(ax, ay, az, bx, by, bz, cos_half, half, peers[j, 0], peers[j, 1],
                         peers[j, 2], hull_radius)
        if min_range <= r < best:
            best = r
    # six planes: toward -x, -y, -z (lower corner) and +x, +y, +z (upper corner)
    apex = (ax, ay, az)
    axis = (bx, by, bz)
    for k in range(3):
        lo, hi = bounds[k], bounds[3 + k]
        if math.isfinite(lo):
            r = plane_range(apex[k] - lo, -axis[k], cos_half)
            if min_range <= r < best:
                best = r
        if math.isfinite(hi):
            r = plane_range(hi - apex[k], axis[k], cos_half)
            if min_range <= r < best:
                best = r
    return best


# ----- the reading model, inlined by the world kernel ----------------------------------
# Per robot the kernel calls these with scalars only (the model is a tuple of floats,
# unpacked once per kernel call by `model`): a sensor function taking the kernel's arrays
# cost 8 % of a 1024-robot step (numba's per-call bookkeeping of array arguments), so the
# beam loop over the arrays stays in the kernel.
SensorModel = collections.namedtuple("SensorModel", [
    "half_angle_rad", "min_range_m", "max_range_m", "resolution_m", "noise_std_m",
    "dropout_probability", "period_s", "mount_x_m", "mount_y_m", "mount_z_m"])


@numba.njit(cache=True, inline="always")
def model(settings):
    """The :class:`SensorModel` of the packed settings (:meth:`SensorConfig.packed`)."""
    return SensorModel(settings[SP_HALF_ANGLE], settings[SP_MIN], settings[SP_MAX],
                       settings[SP_RES], settings[SP_NOISE], settings[SP_DROPOUT],
                       settings[SP_PERIOD], settings[SP_MOUNT], settings[SP_MOUNT + 1],
                       settings[SP_MOUNT + 2])


@numba.njit(cache=True, inline="always")
def body_to_world(rot, x, y, z):
    """Body vector to world frame with the row-major rotation 9-tuple."""
    return (rot[0] * x + rot[1] * y + rot[2] * z,
            rot[3] * x + rot[4] * y + rot[5] * z,
            rot[6] * x + rot[7] * y + rot[8] * z)


@numba.njit(cache=True, inline="always")
def mount_point(sensor, rot, px, py, pz):
    """World position of the transducer on a hull centred at p with rotation ``rot``."""
    mx, my, mz = body_to_world(rot, sensor.mount_x_m, sensor.mount_y_m, sensor.mount_z_m)
    return px + mx, py + my, pz + mz


@numba.njit(cache=True, inline="always")
def sample_due(t_s, next_sample_s):
    """Whether the sensor samples at ``t_s``; between samples it holds its readings."""
    return t_s >= next_sample_s - 1e-9


@numba.njit(cache=True, inline="always")
def next_sample_time(sensor, t_s, next_sample_s):
    """The first sample time after ``t_s`` (on the sensor's own clock)."""
    while next_sample_s <= t_s + 1e-9:
        next_sample_s += sensor.period_s
    return next_sample_s


@numba.njit(cache=True, inline="always")
def read_beam(sensor, true_range_m, normal_draw, uniform_draw):
    """One beam's reading: the true range (:func:`true_range`) plus Gaussian noise,
    quantised to the resolution and clamped to [min, max]; a dropout or an echo beyond
    the maximum range reads ``max_range_m``. A beam draws, from its robot's noise
    stream, one standard normal and then one uniform in [0, 1)."""
    r_min, r_max = sensor.min_range_m, sensor.max_range_m
    if uniform_draw < sensor.dropout_probability or true_range_m > r_max:
        return r_max
    reading = true_range_m + sensor.noise_std_m * normal_draw
    if sensor.resolution_m > 0:
        reading = round(reading / sensor.resolution_m) * sensor.resolution_m
    return min(r_max, max(r_min, reading))
