"""Shared guidance: the path ahead from the observation, LOS aim points, command filters.

Path ahead. The observation gives, in the body frame, the vector ``c`` to the nearest path
point, the unit tangent ``t`` of its segment and the vector to the path point ``L`` (the
env's ``lookahead_m``, 1 m by default) further along the path. With ``w`` = lookahead
minus nearest point, a single corner at distance ``a`` ahead with outgoing tangent ``t2``
satisfies ``w = a t + (L - a) t2`` with ``|t2| = 1``, which gives
``a = (L^2 - |w|^2) / (2 (L - w.t))`` and ``t2 = (w - a t) / (L - a)``; ``w`` parallel to
``t`` and shorter than ``L`` means the path ends ``|w|`` ahead. When the lookahead point
is the final target (the path ends inside the window) a corner before the end cannot be
located; the guidance then heads along the chord to the target. :func:`path_ahead` does
this for the batch, so a controller can build its own aim point at any distance up to
``L`` and see the next turn before it gets there.

Aim point. :func:`aim_point` returns the point ``delta`` ahead of the nearest point along
the path with each corner replaced by a circular fillet of radius ``rho`` (tangent to both
segments; it stays within ``rho (1 / cos(alpha / 2) - 1)`` of the corner, 3.3 cm for a
45 degree turn with rho = 0.4 m). Steering the velocity at the aim point is the
line-of-sight (LOS) law, the paper's eqs. (15)-(17): with the aim point at distance ``l``
and the speed pointed at it (the virtual angle beta_d), V1 = l^2 / 2 decreases.

All functions are vectorised over robots; vectors are world-frame [n, 3] in metres.
"""

from __future__ import annotations

import numpy as np

from baselines.common import unit, wrap


def path_ahead(cross_w: np.ndarray, look_w: np.ndarray, tangent_w: np.ndarray,
               target_w: np.ndarray, lookahead_m: float = 1.0) -> dict[str, np.ndarray]:
    """Decode the next corner (or the path end) within ``lookahead_m`` of the nearest point.

    Returns ``corner`` [n] (bool), ``a`` [n] distance nearest point -> corner (m; or to
    the path end), ``t`` [n, 3], ``t2`` [n, 3] (outgoing tangent, = t without a corner),
    ``end`` [n] (bool: the path ends within the window), ``turn`` [n] (corner angle,
    rad), ``corner_rel`` [n, 3] (robot -> corner) and ``s0`` [n] (arc length of the
    nearest point relative to the corner, negative before it)."""
    big = lookahead_m
    t = unit(tangent_w)
    w = look_w - cross_w
    wt = np.einsum("ni,ni->n", w, t)
    perp = w - wt[:, None] * t
    perp_n = np.linalg.norm(perp, axis=1)
    corner = perp_n > 1e-3
    denom = np.where(corner, 2.0 * (big - wt), 1.0)
    a = np.where(corner, (big**2 - np.einsum("ni,ni->n", w, w)) / denom, big)
    a = np.clip(a, 0.0, big - 1e-3)
    t2 = np.where(corner[:, None], unit(w - a[:, None] * t), t)
    end = ~corner & (wt < big - 1e-3)
    a = np.where(end, np.maximum(wt, 0.0), a)
    turn = np.where(corner, np.arccos(np.clip(np.einsum("ni,ni->n", t, t2), -1.0, 1.0)), 0.0)
    # the lookahead point clamped at the final target: the path ends inside the window and
    # a corner before the end cannot be located from these vectors; head for the target
    clamped = corner & (np.linalg.norm(look_w - target_w, axis=1) < 1e-3)
    if clamped.any():
        corner = corner & ~clamped
        end = end | clamped
        t = np.where(clamped[:, None], unit(w), t)
        t2 = np.where(clamped[:, None], t, t2)
        a = np.where(clamped, np.linalg.norm(w, axis=1), a)
        turn = np.where(clamped, 0.0, turn)
    return {"corner": corner, "a": a, "t": t, "t2": t2, "end": end, "turn": turn,
            "corner_rel": cross_w + a[:, None] * t, "s0": -a}


def aim_point(cross_w: np.ndarray, ahead: dict[str, np.ndarray], delta_m: float | np.ndarray,
              fillet_radius_m: float, max_fillet_m: float = 0.5) -> np.ndarray:
    """Robot -> point ``delta_m`` ahead of the nearest path point along the filleted path
    (the corner given by ``ahead["corner_rel"]``, ``ahead["s0"]``)."""
    t, t2, a, turn = ahead["t"], ahead["t2"], ahead["a"], ahead["turn"]
    n = t.shape[0]
    delta = np.broadcast_to(np.asarray(delta_m, dtype=float), (n,))
    # without a corner: straight on, clamped at the path end
    straight = np.where(ahead["end"], np.minimum(delta, a), delta)
    out = cross_w + straight[:, None] * t
    c = ahead["corner"]
    if not c.any():
        return out
    # fillet half-length along each segment, limited so that it fits the window
    d_f = np.minimum(fillet_radius_m * np.tan(0.5 * turn), max_fillet_m)
    rho = np.where(turn > 1e-6, d_f / np.maximum(np.tan(0.5 * turn), 1e-9), 0.0)
    s = ahead["s0"] + delta  # aim coordinate relative to the corner (polyline arc length)
    corner_pt = ahead["corner_rel"]
    before = s <= -d_f
    after = s >= d_f
    normal = unit(t2 - np.einsum("ni,ni->n", t, t2)[:, None] * t)
    phi = turn * np.clip((s + d_f) / np.maximum(2.0 * d_f, 1e-9), 0.0, 1.0)
    p0 = corner_pt - d_f[:, None] * t
    arc = p0 + (rho * np.sin(phi))[:, None] * t + (rho * (1.0 - np.cos(phi)))[:, None] * normal
    on_corner = np.where(before[:, None], corner_pt + s[:, None] * t,
                         np.where(after[:, None], corner_pt + s[:, None] * t2, arc))
    return np.where(c[:, None], on_corner, out)


def fillet_acceleration(ahead: dict[str, np.ndarray], speed_mps: np.ndarray,
                        fillet_radius_m: float, max_fillet_m: float = 0.5) -> np.ndarray:
    """Centripetal acceleration [n, 3] (m/s^2) of flying the corner fillet at ``speed_mps``,
    while the nearest path point lies within the fillet's extent (else zero)."""
    t, t2, turn = ahead["t"], ahead["t2"], ahead["turn"]
    d_f = np.minimum(fillet_radius_m * np.tan(0.5 * turn), max_fillet_m)
    rho = np.where(turn > 1e-6, d_f / np.maximum(np.tan(0.5 * turn), 1e-9), np.inf)
    normal = unit(t2 - np.einsum("ni,ni->n", t, t2)[:, None] * t)
    centre = ahead["corner_rel"] - d_f[:, None] * t + np.where(
        np.isfinite(rho), rho, 0.0)[:, None] * normal
    inside = ahead["corner"] & (turn > 0.05) & (np.abs(ahead["s0"]) <= d_f)
    mag = np.where(inside, speed_mps**2 / np.where(np.isfinite(rho), rho, 1.0), 0.0)
    return mag[:, None] * unit(np.where(inside[:, None], centre, 0.0))


def corner_speed(ahead: dict[str, np.ndarray], cruise_mps: float, fillet_radius_m: float,
                 turn_rate_radps: float, min_mps: float, brake_m: float = 0.5,
                 max_fillet_m: float = 0.5) -> np.ndarray:
    """Cruise speed [n] lowered before a corner so that the fillet is flown at no more
    than ``turn_rate_radps`` (speed = rate x fillet radius), ramping down over ``brake_m``
    before the fillet starts."""
    turn = ahead["turn"]
    d_f = np.minimum(fillet_radius_m * np.tan(0.5 * turn), max_fillet_m)
    rho = d_f / np.maximum(np.tan(0.5 * turn), 1e-9)
    slow = np.clip(turn_rate_radps * rho, min_mps, cruise_mps)
    ramp = np.clip(1.0 - (-ahead["s0"] - d_f) / brake_m, 0.0, 1.0)
    return np.where(ahead["corner"] & (turn > 0.05), cruise_mps - (cruise_mps - slow) * ramp,
                    cruise_mps)


class AngleCommandFilter:
    """Second-order, critically damped command filter for an angle reference.

    x_ddot = omega^2 wrap(ref - x) - 2 omega x_dot, integrated exactly enough with
    ``substeps`` Euler steps per control step; gives a smooth reference with its first
    and second derivatives (what the sliding-mode law needs instead of numerically
    differentiating a noisy guidance angle). State arrays are [n]."""

    def __init__(self, omega_radps: float, dt_s: float, rate_limit_radps: float = np.inf,
                 substeps: int = 4):
        self.omega = float(omega_radps)
        self.dt = float(dt_s)
        self.rate_limit = float(rate_limit_radps)
        self.substeps = int(substeps)
        self.x = np.zeros(0)
        self.xd = np.zeros(0)
        self.xdd = np.zeros(0)

    def resize(self, n: int) -> None:
        if self.x.shape[0] != n:
            self.x, self.xd, self.xdd = np.zeros(n), np.zeros(n), np.zeros(n)

    def reset(self, mask: np.ndarray, value: np.ndarray) -> None:
        self.x[mask] = value[mask]
        self.xd[mask] = 0.0
        self.xdd[mask] = 0.0

    def step(self, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h = self.dt / self.substeps
        w = self.omega
        for _ in range(self.substeps):
            xdd = w * w * wrap(ref - self.x) - 2.0 * w * self.xd
            self.xd = np.clip(self.xd + h * xdd, -self.rate_limit, self.rate_limit)
            self.x = wrap(self.x + h * self.xd)
            self.xdd = xdd
        return self.x.copy(), self.xd.copy(), self.xdd.copy()


def course_to_attitude(direction_w: np.ndarray, max_pitch_rad: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Desired yaw (rad) and pitch (rad, positive nose down) that point the surge axis
    along ``direction_w``; the pitch is limited to +-``max_pitch_rad``."""
    psi_d = np.arctan2(direction_w[:, 1], direction_w[:, 0])
    theta_d = -np.arctan2(direction_w[:, 2], np.hypot(direction_w[:, 0], direction_w[:, 1]))
    return psi_d, np.clip(theta_d, -max_pitch_rad, max_pitch_rad)


def surface_guard(direction_w: np.ndarray, depth_m: np.ndarray, min_depth_m: float,
                  climb_gain: float) -> np.ndarray:
    """Limit the climb of a desired unit direction near the surface: the hull centre must
    stay deeper than ``min_depth_m`` (the depth gauge is part of the observation). The
    climb rate (as a share of the speed) is at most ``climb_gain * (depth - min_depth)``,
    and below zero (a gentle dive) once above the limit."""
    out = direction_w.copy()
    limit = climb_gain * (depth_m - min_depth_m)
    out[:, 2] = np.minimum(out[:, 2], limit)
    return unit(out)


def mix_commands(surge: np.ndarray, yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Actions [n, 3] with the yaw command given priority over surge in the shared
    propeller budget (|surge| + |yaw| <= 1, so the differential thrust never saturates)."""
    yaw = np.clip(yaw, -1.0, 1.0)
    surge = np.clip(surge, -1.0, 1.0)
    surge = np.sign(surge) * np.minimum(np.abs(surge), 1.0 - np.abs(yaw))
    return np.stack([surge, yaw, np.clip(pitch, -1.0, 1.0)], axis=1)
