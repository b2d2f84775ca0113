"""The task's reward: its named terms, their default weights, and the per-step terms.

A reward function is a :class:`RewardFunction` (its term names in summation order, their
default weights and the id the kernel knows it by) plus a numba function that writes one
robot's terms for one step from a :data:`RewardInputs` record. The world kernel calls
:func:`step_reward`, which picks the function by the kernel setting (the id of
``TaskConfig.reward``) and sums the terms in order. Another reward (a later env version)
adds its terms function, its entry in :data:`REWARD_FUNCTIONS` and its branch in
:func:`step_reward`; the kernel stays as it is.

Numba's on-disk cache keys the kernel by ``world.py`` alone and does not see an edit of
a function it inlines or of a module constant it reads: after editing this file (or
``sensor.py``, ``path.py``), delete ``sur_gym/__pycache__/world.*`` (``.nbi``/``.nbc``).
Touching ``world.py`` did not always do (a changed ``path.TRACK_CAPTURE_M`` kept the old
kernel).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from collections.abc import Mapping

import numba

# ----- SUR-Obstacles-v0 ----------------------------------------------------------------
REWARD_TERMS = ("progress", "path_error", "time", "effort", "smoothness", "proximity",
                "collision", "reached")
R_PROGRESS, R_PATH, R_TIME, R_EFFORT, R_SMOOTH, R_PROXIMITY, R_COLLISION, R_REACHED = range(
    len(REWARD_TERMS))

DEFAULT_REWARD_WEIGHTS = {
    "progress": 10.0,  # per metre of path covered
    "path_error": 2.0,  # per metre of distance from the path, per second
    "time": 0.5,  # per second
    "effort": 0.1,  # per mean squared command, per second
    "smoothness": 0.5,  # per mean squared command change, per step
    "proximity": 5.0,  # per second at zero clearance, fading out at the safety band
    "collision": 100.0,
    "reached": 50.0,
}
assert tuple(DEFAULT_REWARD_WEIGHTS) == REWARD_TERMS

# ----- SUR-Obstacles-v1: a reward that ranks outcomes ----------------------------------
# The same terms, in the same order, measured in shares of an episode: progress as the
# share of the path covered (potential-based, it sums to the share gained and completes
# to the whole on success), every per-step cost as a rate per share of the time limit
# spent (dt / time limit), each bounded by 1 at its worst, so that over any episode
# costs sum to at most ``cost_budget`` and the outcome terms rank every episode:
# success > time-out > collision (docs/environment.md, Rewards, proves it).
RANKED_WEIGHTS = {
    "progress": 10.0,  # for the whole path; completes to 10 on success
    "path_error": 2.0,  # a whole time limit at PATH_ERROR_SCALE_M or more off the path
    "time": 2.0,  # a whole time limit
    "effort": 0.5,  # a whole time limit at full command on every actuator
    "smoothness": 0.5,  # a whole time limit of full-range command reversals every step
    "proximity": 2.0,  # a whole time limit touching; fades out at the safety band
    "collision": 30.0,
    "reached": 50.0,  # well above the budget: success is the benchmark's first metric
}
assert tuple(RANKED_WEIGHTS) == REWARD_TERMS
#: path distance at which the v1 path-error rate saturates
PATH_ERROR_SCALE_M = 0.5
_PER_STEP_COSTS = ("path_error", "time", "effort", "smoothness", "proximity")

#: kernel ids of the reward functions (the kernel setting ``world.K_REWARD``)
REWARD_V0_ID = 0
REWARD_V1_ID = 1

#: What a reward function may read about one robot's step, built by the world kernel
#: once the robot has been observed. ``action`` is this step's command clipped to
#: [-1, 1], ``previous_action`` the one before; ``progress_m`` is the arc length gained.
RewardInputs = collections.namedtuple("RewardInputs", [
    "dt_s", "safety_band_m", "time_s", "time_limit_s", "progress_m", "path_length_m",
    "path_distance_m", "path_fraction", "target_distance_m", "clearance_m",
    "obstacle_active", "collision", "reached", "truncated", "action", "previous_action"])


@dataclasses.dataclass(frozen=True)
class RewardFunction:
    """A reward's name, its term names (the order they are summed in), their default
    weights and its kernel id."""

    name: str
    kernel_id: int
    terms: tuple[str, ...]
    default_weights: Mapping[str, float]

    def weights(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """The default weights with ``overrides`` applied; an unknown term or a weight
        that is not a finite number raises ``ValueError`` naming it."""
        weights = dict(self.default_weights)
        for key, value in (overrides or {}).items():
            if key not in weights:
                raise ValueError(f"unknown reward weight {key!r}; known: {sorted(weights)}")
            try:
                weights[key] = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"reward weight {key!r} must be a number, got "
                                 f"{value!r}") from None
            if not math.isfinite(weights[key]):
                raise ValueError(f"reward weight {key!r} must be finite, got {value!r}")
        return weights


REWARD_FUNCTIONS = {
    "v0": RewardFunction("v0", REWARD_V0_ID, REWARD_TERMS, DEFAULT_REWARD_WEIGHTS),
    "v1": RewardFunction("v1", REWARD_V1_ID, REWARD_TERMS, RANKED_WEIGHTS),
}


def cost_budget(weights: Mapping[str, float], dt_s: float, time_limit_s: float) -> float:
    """The most that v1's per-step costs can sum to over one episode: each weight is the
    cost of a whole time limit at the term's worst, and an episode lasts at most
    ``ceil(time_limit_s / dt_s)`` steps (the last may overrun the limit by under a step)."""
    steps = math.ceil(time_limit_s / dt_s - 1e-9)
    return sum(weights[k] for k in _PER_STEP_COSTS) * steps * dt_s / time_limit_s


@numba.njit(cache=True, inline="always")
def v0_terms(weights, step, out):
    """SUR-Obstacles-v0's terms (docs/environment.md, Rewards) into ``out``."""
    dt = step.dt_s
    a0, a1, a2 = step.action
    p0, p1, p2 = step.previous_action
    out[R_PROGRESS] = weights[R_PROGRESS] * step.progress_m
    out[R_PATH] = -weights[R_PATH] * step.path_distance_m * dt
    out[R_TIME] = -weights[R_TIME] * dt
    out[R_EFFORT] = -weights[R_EFFORT] * (a0 * a0 + a1 * a1 + a2 * a2) / 3.0 * dt
    change = (a0 - p0) ** 2 + (a1 - p1) ** 2 + (a2 - p2) ** 2
    out[R_SMOOTH] = -weights[R_SMOOTH] * change / 3.0
    out[R_PROXIMITY] = (-weights[R_PROXIMITY]
                        * max(0.0, 1.0 - step.clearance_m / step.safety_band_m) * dt)
    out[R_COLLISION] = -weights[R_COLLISION] if step.collision else 0.0
    out[R_REACHED] = weights[R_REACHED] if step.reached else 0.0


@numba.njit(cache=True, inline="always")
def v1_terms(weights, step, out):
    """SUR-Obstacles-v1's terms (docs/environment.md, Rewards) into ``out``."""
    share = step.dt_s / step.time_limit_s  # of the episode's time budget, this step
    a0, a1, a2 = step.action
    p0, p1, p2 = step.previous_action
    length = max(step.path_length_m, 1e-9)
    out[R_PROGRESS] = weights[R_PROGRESS] * step.progress_m / length
    # the paper's own avoidance leaves the path: no path error while an obstacle is near
    off_path = 0.0 if step.obstacle_active else min(step.path_distance_m / PATH_ERROR_SCALE_M,
                                                      1.0)
    out[R_PATH] = -weights[R_PATH] * off_path * share
    out[R_TIME] = -weights[R_TIME] * share
    out[R_EFFORT] = -weights[R_EFFORT] * (a0 * a0 + a1 * a1 + a2 * a2) / 3.0 * share
    change = (a0 - p0) ** 2 + (a1 - p1) ** 2 + (a2 - p2) ** 2  # at most 3 * 2^2
    out[R_SMOOTH] = -weights[R_SMOOTH] * change / 12.0 * share
    near = min(1.0, max(0.0, 1.0 - step.clearance_m / step.safety_band_m))
    out[R_PROXIMITY] = -weights[R_PROXIMITY] * near * share
    out[R_COLLISION] = -weights[R_COLLISION] if step.collision else 0.0
    # on success the progress completes: the rest of the path is paid with the bonus
    out[R_REACHED] = (weights[R_REACHED] + weights[R_PROGRESS] * (1.0 - step.path_fraction)
                      if step.reached else 0.0)


@numba.njit(cache=True, inline="always")
def step_reward(reward_id, weights, step, out):
    """The terms of reward ``reward_id`` into ``out``; returns the reward, their sum in
    term order (so Python's ``sum(info["reward_terms"].values())`` is the same float)."""
    if reward_id == REWARD_V0_ID:
        v0_terms(weights, step, out)
    elif reward_id == REWARD_V1_ID:
        v1_terms(weights, step, out)
    total = 0.0
    for j in range(out.shape[0]):
        total += out[j]
    return total
