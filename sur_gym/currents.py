"""Ocean current and external disturbance force w_e, both first-order Gauss-Markov.

Per robot: the horizontal current has a speed and a direction, each relaxing to its mean
with correlation time tau and driven by white noise (the discrete exact update below);
the disturbance force is a 3-D Gauss-Markov vector with stationary std ``max/2`` per
axis, clipped to the norm bound ``max`` (the brief's "bounded external force noise").
The current is piecewise constant over one control step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sur_gym.noise import normal

# parameters [n_robots, DIST_PARAM_SIZE]
D_MEAN_SPEED = 0  # m/s
D_MEAN_DIRECTION = 1  # rad, direction the water flows toward
D_SPEED_STD = 2  # m/s
D_DIRECTION_STD = 3  # rad
D_CURRENT_TAU = 4  # s
D_FORCE_MAX = 5  # N
D_FORCE_TAU = 6  # s
DIST_PARAM_SIZE = 7
# state [n_robots, DIST_STATE_SIZE]
S_SPEED, S_DIRECTION, S_FX, S_FY, S_FZ = 0, 1, 2, 3, 4
DIST_STATE_SIZE = 5


def disturbance_parameters(spec) -> np.ndarray:
    """Pack a scenario's ``DisturbanceSpec`` (current and force noise) for one robot."""
    out = np.zeros(DIST_PARAM_SIZE)
    out[D_MEAN_SPEED] = spec.current.speed_mps
    out[D_MEAN_DIRECTION] = spec.current.direction_rad
    out[D_SPEED_STD] = spec.current.speed_std_mps
    out[D_DIRECTION_STD] = spec.current.direction_std_rad
    out[D_CURRENT_TAU] = spec.current.correlation_time_s
    out[D_FORCE_MAX] = spec.force_noise.max_n
    out[D_FORCE_TAU] = spec.force_noise.correlation_time_s
    return out


def initial_disturbance_state(par: np.ndarray) -> np.ndarray:
    """Start at the mean current and zero force (the stream then drives them)."""
    out = np.zeros(DIST_STATE_SIZE)
    out[S_SPEED] = par[D_MEAN_SPEED]
    out[S_DIRECTION] = par[D_MEAN_DIRECTION]
    return out


@numba.njit(cache=True, inline="always")
def _gauss_markov(x, mean, std, tau, dt, xi):
    a = math.exp(-dt / tau)
    return mean + (x - mean) * a + std * math.sqrt(1.0 - a * a) * xi


@numba.njit(cache=True)
def advance_disturbance(par, st, streams, i, dt_s, current_out, force_out):
    """One control step of robot ``i``; writes the world-frame current and force."""
    # draws only for the noisy parts of this scene (a fixed choice per episode, so a
    # robot's stream stays a function of its seed and step count)
    if par[D_SPEED_STD] > 0.0 or par[D_DIRECTION_STD] > 0.0:
        xi_speed = normal(streams, i)
        xi_dir = normal(streams, i)
        st[S_SPEED] = max(0.0, _gauss_markov(st[S_SPEED], par[D_MEAN_SPEED],
                                             par[D_SPEED_STD], par[D_CURRENT_TAU], dt_s,
                                             xi_speed))
        st[S_DIRECTION] = _gauss_markov(st[S_DIRECTION], par[D_MEAN_DIRECTION],
                                        par[D_DIRECTION_STD], par[D_CURRENT_TAU], dt_s, xi_dir)
    fmax = par[D_FORCE_MAX]
    if fmax > 0.0:
        fstd = 0.5 * fmax
        tau = par[D_FORCE_TAU]
        st[S_FX] = _gauss_markov(st[S_FX], 0.0, fstd, tau, dt_s, normal(streams, i))
        st[S_FY] = _gauss_markov(st[S_FY], 0.0, fstd, tau, dt_s, normal(streams, i))
        st[S_FZ] = _gauss_markov(st[S_FZ], 0.0, fstd, tau, dt_s, normal(streams, i))
        norm = math.sqrt(st[S_FX] ** 2 + st[S_FY] ** 2 + st[S_FZ] ** 2)
        if norm > fmax:
            scale = fmax / norm
            st[S_FX] *= scale
            st[S_FY] *= scale
            st[S_FZ] *= scale
    current_out[0] = st[S_SPEED] * math.cos(st[S_DIRECTION])
    current_out[1] = st[S_SPEED] * math.sin(st[S_DIRECTION])
    current_out[2] = 0.0
    force_out[0] = st[S_FX]
    force_out[1] = st[S_FY]
    force_out[2] = st[S_FZ]
