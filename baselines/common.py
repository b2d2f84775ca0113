"""Shared, batched helpers: decoding the observation, rotations, angles, per-robot state.

Every classical controller starts its ``act`` with :func:`decode`, which turns the flat
observation batch ``[n, obs_dim]`` (layout: :func:`sur_gym.world.observation_layout`) into
named arrays and world-frame vectors. Nothing here reads the simulator: the only inputs
are the observation and the sensor's *nominal* geometry (:class:`sur_gym.sensor.SensorConfig`,
the env default unless the caller passes another).

Frames: world x, y horizontal, z up; body x forward, y port, z up; positive pitch is nose
down. ``R = rotation(phi, theta, psi)`` maps body to world (paper eq. 2). Because the
target is fixed, ``-R @ target_body`` is the robot's position in a *target-fixed* world
frame (origin at the final target, world axes); the obstacle memory and the ACO planner
store points in that frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sur_gym.sensor import SensorConfig


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angle(s) wrapped to [-pi, pi) (rad)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def rotation(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Body-to-world rotations [n, 3, 3] (Z-Y-X, paper eq. 2), vectorised over robots."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    rot = np.empty((np.size(phi), 3, 3))
    rot[:, 0, 0] = cp * ct
    rot[:, 0, 1] = cp * st * sf - sp * cf
    rot[:, 0, 2] = cf * st * cp + sp * sf
    rot[:, 1, 0] = sp * ct
    rot[:, 1, 1] = sp * st * sf + cp * cf
    rot[:, 1, 2] = cf * sp * st - cp * sf
    rot[:, 2, 0] = -st
    rot[:, 2, 1] = sf * ct
    rot[:, 2, 2] = cf * ct
    return rot


def to_world(rot: np.ndarray, vec_body: np.ndarray) -> np.ndarray:
    """World-frame vectors [n, 3] of body-frame vectors [n, 3]."""
    return np.einsum("nij,nj->ni", rot, vec_body)


def unit(vec: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """Unit vectors along the last axis (zero vectors stay zero)."""
    norm = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec / np.maximum(norm, eps)


@dataclasses.dataclass
class Decoded:
    """One observation batch as named arrays. Shapes [n] or [n, 3]; SI units."""

    vel_b: np.ndarray  # u, v, w over ground, body frame (m/s)
    omega_b: np.ndarray  # p, q, r (rad/s)
    phi: np.ndarray  # roll (rad)
    theta: np.ndarray  # pitch, positive nose down (rad)
    psi: np.ndarray  # yaw (rad)
    depth: np.ndarray  # depth of the hull centre (m, positive down)
    progress: np.ndarray  # 0..1 along the reference path
    prev_action: np.ndarray  # last saturated command [n, 3]
    ranges_m: np.ndarray  # sensor readings [n, n_beams] (m); max range = no echo
    rot: np.ndarray  # body -> world [n, 3, 3]
    vel_w: np.ndarray  # velocity over ground, world frame (m/s)
    cross_w: np.ndarray  # robot -> nearest path point, world frame (m)
    look_w: np.ndarray  # robot -> path point 1 m further along, world frame (m)
    tangent_w: np.ndarray  # unit tangent of the current path segment, world frame
    target_w: np.ndarray  # robot -> final target, world frame (m)
    pos: np.ndarray  # robot position in the target-fixed world frame (m) = -target_w

    @property
    def n(self) -> int:
        return self.psi.shape[0]

    @property
    def speed(self) -> np.ndarray:
        return np.linalg.norm(self.vel_b, axis=1)

    @property
    def psi_rate(self) -> np.ndarray:
        """Euler yaw rate d(psi)/dt (rad/s), eq. (2)."""
        return (np.sin(self.phi) * self.omega_b[:, 1]
                + np.cos(self.phi) * self.omega_b[:, 2]) / np.cos(self.theta)

    @property
    def theta_rate(self) -> np.ndarray:
        """Euler pitch rate d(theta)/dt (rad/s), eq. (2)."""
        return np.cos(self.phi) * self.omega_b[:, 1] - np.sin(self.phi) * self.omega_b[:, 2]


def decode(policy, obs: np.ndarray, max_range_m: float) -> Decoded:
    """Decode a checked observation batch (float64 [n, obs_dim]) of ``policy``'s layout."""
    f = policy.field
    att = f(obs, "attitude")
    phi, theta = att[:, 0], att[:, 1]
    psi = np.arctan2(att[:, 2], att[:, 3])
    rot = rotation(phi, theta, psi)
    target_w = to_world(rot, f(obs, "target_body_m"))
    return Decoded(
        vel_b=f(obs, "velocity_body_mps"),
        omega_b=f(obs, "angular_velocity_radps"),
        phi=phi, theta=theta, psi=psi,
        depth=f(obs, "depth_m")[:, 0],
        progress=f(obs, "progress")[:, 0],
        prev_action=f(obs, "previous_action"),
        ranges_m=f(obs, "sensor_range") * max_range_m,
        rot=rot,
        vel_w=to_world(rot, f(obs, "velocity_body_mps")),
        cross_w=to_world(rot, f(obs, "cross_track_body_m")),
        look_w=to_world(rot, f(obs, "lookahead_body_m")),
        tangent_w=to_world(rot, f(obs, "path_tangent_body")),
        target_w=target_w,
        pos=-target_w,
    )


def scenario_reset(policy, obs, scenarios, mask, n_before: int, why: str
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The checked observation batch and the robots to reset, for a policy whose reset
    needs each robot's scenario (``needs_scenarios``; ``why`` says what for): one scenario
    per robot or a ``ValueError`` naming the policy; every robot when the batch size
    differs from the ``n_before`` robots it held."""
    arr = policy.check_obs(obs)
    n = arr.shape[0]
    if scenarios is None or len(scenarios) != n:
        raise ValueError(f"{policy.name}: reset needs the scenario of each of the {n} robots "
                         f"({why})")
    return arr, reset_mask(mask, n) if n == n_before else np.ones(n, dtype=bool)


def reset_mask(mask, n: int) -> np.ndarray:
    """A boolean mask [n] from ``None`` (all), a boolean array or an index list."""
    if mask is None:
        return np.ones(n, dtype=bool)
    arr = np.asarray(mask)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise ValueError(f"reset mask has shape {arr.shape}, expected ({n},)")
        return arr.copy()
    out = np.zeros(n, dtype=bool)
    out[arr.astype(int)] = True
    return out


def sensor_geometry(sensor: SensorConfig) -> dict[str, object]:
    """The nominal beam geometry the controllers assume (body frame, m and rad)."""
    return {
        "mount_b": np.asarray(sensor.mount_m, dtype=float),
        "dirs_b": sensor.unit_directions(),
        "half_angle": 0.5 * sensor.cone_angle_rad,
        "min_range": float(sensor.min_range_m),
        "max_range": float(sensor.max_range_m),
    }


def angle_of(vec: np.ndarray) -> np.ndarray:
    """Horizontal angle (rad, counter-clockwise from world x) of world vectors [n, 3]."""
    return np.arctan2(vec[..., 1], vec[..., 0])


def elevation_of(vec: np.ndarray) -> np.ndarray:
    """Climb angle (rad, positive up) of world vectors [n, 3]."""
    return np.arctan2(vec[..., 2], np.hypot(vec[..., 0], vec[..., 1]))

