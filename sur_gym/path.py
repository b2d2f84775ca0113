"""Reference paths from waypoints (straight segments): projection, arc length, distance.

The tracking errors of eq. (14) are taken from the projection in :mod:`sur_gym.world`.

A robot's path is ``waypoints [max_waypoints, 3]`` with a count and the cumulative arc
length at each waypoint. The projection keeps a per-robot segment index that only moves
forward (searching a short window ahead), so a path that doubles back on itself is
followed in order instead of jumping to a later, nearer segment.

SUR-Obstacles-v2 bounds the search by arc length and by distance instead (:func:`track`):
each step the path point moves to the nearest point within ``TRACK_SPEED_MPS`` x dt of
arc of it (while the robot is within ``TRACK_CAPTURE_M`` of it, or an obstacle blocks
it), or jumps up to ``TRACK_AHEAD_M`` ahead to a nearer point within ``TRACK_CAPTURE_M``
of the robot. The jump lets it cross to the next leg on the inside of a corner (the two
near points there lie twice the robot's offset apart); the two bounds keep it from
crossing a bend to a later leg that the robot swam straight towards, and from running
down the path beside a robot that has left it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

SEARCH_WINDOW = 3  # segments ahead of the current one considered by the projection
#: how a robot's path point is found (``TaskConfig.path_tracking`` -> the kernel's id):
#: the nearest in a window of segments (:func:`project`, v0 and v1) or the tracked point
#: (:func:`track`, v2)
TRACKING_IDS = {"nearest": 0, "tracked": 1}
#: how fast the tracked path point (v2) follows its nearest point along the path (m of
#: arc per s): about 3x the robot's top speed
TRACK_SPEED_MPS = 1.0
#: how far ahead the tracked path point (v2) may jump in one step (m of arc): a 1 m
#: offset on the inside of a corner (the two near points 2 m of arc apart), under the
#: 2.8 m of arc between the legs of pool_tracking's U (1.4 m apart)
TRACK_AHEAD_M = 2.0
#: how near the robot the tracked point must be to follow it or to jump to (m): wider
#: than SMC-APF's swerves once it is past an obstacle's activation radius (at 1 m it
#: lost procedural episodes on the inside of corners), narrower than the 2-4 m by which
#: ppo-v5 strays beside case1_tracking's path
TRACK_CAPTURE_M = 1.5


def cumulative_length(waypoints: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


@numba.njit(cache=True)
def project(px, py, pz, wps, cum, n_wp, seg_hint, out):
    """Project a point on the path. Writes ``out = [closest x, y, z, tangent x, y, z,
    arc length s, distance]`` and returns the (new, never smaller) segment index."""
    best_d2 = np.inf
    best_seg = seg_hint
    last = min(n_wp - 2, seg_hint + SEARCH_WINDOW)
    for k in range(seg_hint, last + 1):
        x0, y0, z0 = wps[k, 0], wps[k, 1], wps[k, 2]
        dx, dy, dz = wps[k + 1, 0] - x0, wps[k + 1, 1] - y0, wps[k + 1, 2] - z0
        l2 = dx * dx + dy * dy + dz * dz
        s = ((px - x0) * dx + (py - y0) * dy + (pz - z0) * dz) / l2 if l2 > 0 else 0.0
        s = min(1.0, max(0.0, s))
        cx, cy, cz = x0 + s * dx, y0 + s * dy, z0 + s * dz
        d2 = (px - cx) ** 2 + (py - cy) ** 2 + (pz - cz) ** 2
        if d2 < best_d2 - 1e-12:
            best_d2 = d2
            best_seg = k
            ln = math.sqrt(l2) if l2 > 0 else 1.0
            out[0], out[1], out[2] = cx, cy, cz
            out[3], out[4], out[5] = dx / ln, dy / ln, dz / ln
            out[6] = cum[k] + s * math.sqrt(l2)
    out[7] = math.sqrt(best_d2)
    return best_seg


@numba.njit(cache=True)
def _nearest_in(px, py, pz, wps, cum, n_wp, lo, hi):
    """The nearest point to (px, py, pz) among the path points of arc length in [lo, hi]:
    ``(segment, squared distance, x, y, z, tangent x, y, z, arc length)``."""
    best = (0, np.inf, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, lo)
    for k in range(n_wp - 1):
        if cum[k + 1] < lo:
            continue
        if cum[k] > hi:
            break
        x0, y0, z0 = wps[k, 0], wps[k, 1], wps[k, 2]
        dx, dy, dz = wps[k + 1, 0] - x0, wps[k + 1, 1] - y0, wps[k + 1, 2] - z0
        ln = cum[k + 1] - cum[k]
        f = 0.0
        if ln > 0:
            f = ((px - x0) * dx + (py - y0) * dy + (pz - z0) * dz) / (ln * ln)
            # the part of this segment inside [lo, hi], as fractions of it
            f = min(1.0, max(0.0, min((hi - cum[k]) / ln, max((lo - cum[k]) / ln, f))))
        cx, cy, cz = x0 + f * dx, y0 + f * dy, z0 + f * dz
        d2 = (px - cx) ** 2 + (py - cy) ** 2 + (pz - cz) ** 2
        if d2 < best[1] - 1e-12:
            inv = 1.0 / ln if ln > 0 else 1.0
            best = (k, d2, cx, cy, cz, dx * inv, dy * inv, dz * inv, cum[k] + f * ln)
    return best


@numba.njit(cache=True)
def track(px, py, pz, wps, cum, n_wp, s_old, step_m, ahead_m, capture_m, blocked, out):
    """The path point of a robot at (px, py, pz) whose last one was at arc length
    ``s_old``. It moves to the nearest point within ``step_m`` of arc of it while the
    robot is within ``capture_m`` of it or it is ``blocked`` (an obstacle near it:
    avoidance leaves the path there), and stays put otherwise; either way it jumps
    instead to a nearer point up to ``ahead_m`` further along if that one is within
    ``capture_m`` of the robot. Writes ``out`` as :func:`project` does and returns the
    index of the segment it lies on."""
    total = cum[n_wp - 1]
    best = _nearest_in(px, py, pz, wps, cum, n_wp, s_old, s_old)
    if blocked or best[1] <= capture_m * capture_m:
        best = _nearest_in(px, py, pz, wps, cum, n_wp, max(0.0, s_old - step_m),
                           min(total, s_old + step_m))
    if s_old + step_m < total:
        far = _nearest_in(px, py, pz, wps, cum, n_wp, s_old + step_m,
                          min(total, s_old + ahead_m))
        if far[1] <= capture_m * capture_m and far[1] < best[1] - 1e-12:
            best = far
    out[0], out[1], out[2] = best[2], best[3], best[4]
    out[3], out[4], out[5] = best[5], best[6], best[7]
    out[6] = best[8]
    out[7] = math.sqrt(best[1])
    return best[0]


@numba.njit(cache=True)
def point_at(wps, cum, n_wp, s, out):
    """The path point at arc length s (clamped to the path)."""
    total = cum[n_wp - 1]
    s = min(total, max(0.0, s))
    k = 0
    while k < n_wp - 2 and cum[k + 1] < s:
        k += 1
    seg_len = cum[k + 1] - cum[k]
    f = (s - cum[k]) / seg_len if seg_len > 0 else 0.0
    for j in range(3):
        out[j] = wps[k, j] + f * (wps[k + 1, j] - wps[k, j])


def distance_to_polyline(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Exact distance of each point [T, 3] to the whole polyline (vectorised; metrics)."""
    points = np.asarray(points, float)
    a = np.asarray(waypoints, float)[:-1]
    b = np.asarray(waypoints, float)[1:]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(axis=1), 1e-18)
    ap = points[:, None, :] - a[None, :, :]
    s = np.clip((ap * ab[None]).sum(axis=2) / l2[None], 0.0, 1.0)
    closest = a[None] + s[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=2)).min(axis=1)
