"""The task's settings as one typed, frozen config (as safety-gymnasium types its configs).

:class:`TaskConfig` holds what the task adds to the physics and the sensor: the control
step, the guidance lookahead, the safety band and cost margin, and the reward (which
function, its weights). :class:`sur_gym.world.World` takes it; the env faces build it
from their keyword arguments, so ``gym.make("SUR-Obstacles-v0", dt_s=0.05,
reward_weights={...})`` works. The robot (:class:`~sur_gym.parameters.SURParams`) and
the sensor (:class:`~sur_gym.sensor.SensorConfig`) keep their own configs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from sur_gym.checks import FieldChecks
from sur_gym.path import TRACKING_IDS
from sur_gym.reward import REWARD_FUNCTIONS, RewardFunction

# The settings' allowed ranges (docs/robustness.md).
MIN_DT_S = 1e-3  # an episode of the longest time limit (1 h) stays 3.6 M steps at most
MAX_DT_S = 2.0  # the longest control period training uses (action_repeat 20 x 0.1 s)
MAX_SUBSTEPS = 1000
MAX_INTEGRATION_STEP_S = 0.2  # dt_s / substeps: twice the default, RK4 stays accurate
MAX_LOOKAHEAD_M = 100.0
MAX_BAND_M = 10.0  # safety band and cost margin, hull-surface clearances
MAX_REWARD_WEIGHT = 1e6


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Task settings; invalid values raise ``ValueError`` naming the field.

    ``reward_weights`` may give some of the reward's weights; the config keeps them all
    (defaults filled in), in term order."""

    dt_s: float = 0.1  # control step (the sensor's 10 Hz)
    substeps: int = 1  # RK4 substeps per control step
    lookahead_m: float = 1.0  # arc length ahead of the lookahead_body_m point
    safety_band_m: float = 0.1  # clearance at which the proximity penalty fades to 0
    cost_margin_m: float = 0.05  # clearance below which info["cost"] is 1
    reward_weights: Mapping[str, float] | None = None
    reward: str = "v0"  # a key of sur_gym.reward.REWARD_FUNCTIONS
    # how the path point (observation, progress, tracking error) is found: "nearest" (v0,
    # v1) or "tracked" (v2: it follows the robot along the path, not across a bend or
    # away from it, and the target counts only once it is at the path's end;
    # sur_gym.path.track)
    path_tracking: str = "nearest"

    def __post_init__(self):
        checks = FieldChecks()
        values = {
            "dt_s": checks.number("dt_s", self.dt_s, MIN_DT_S, MAX_DT_S, unit="s"),
            "substeps": checks.number("substeps", self.substeps, 1, MAX_SUBSTEPS, whole=True),
            "lookahead_m": checks.number("lookahead_m", self.lookahead_m, 0.0, MAX_LOOKAHEAD_M,
                                         unit="m"),
            "safety_band_m": checks.number("safety_band_m", self.safety_band_m, 0.0,
                                           MAX_BAND_M, low_open=True, unit="m"),
            "cost_margin_m": checks.number("cost_margin_m", self.cost_margin_m, 0.0,
                                           MAX_BAND_M, unit="m"),
        }
        step_s = values["dt_s"] / values["substeps"]
        if step_s > MAX_INTEGRATION_STEP_S:  # (False when either is NaN: reported)
            checks.add(f"substeps: dt_s / substeps = {step_s:g} s, the RK4 step, must be at "
                       f"most {MAX_INTEGRATION_STEP_S:g} s: use substeps >= "
                       f"{math.ceil(values['dt_s'] / MAX_INTEGRATION_STEP_S)}")
        if not isinstance(self.reward, str) or self.reward not in REWARD_FUNCTIONS:
            checks.add(f"reward: unknown reward {self.reward!r}; known: "
                       f"{sorted(REWARD_FUNCTIONS)}")
        if not isinstance(self.path_tracking, str) or self.path_tracking not in TRACKING_IDS:
            checks.add(f"path_tracking: unknown path tracking {self.path_tracking!r}; known: "
                       f"{list(TRACKING_IDS)}")
        overrides = self.reward_weights if self.reward_weights is not None else {}
        if not isinstance(overrides, Mapping):
            checks.add(f"reward_weights: must be a mapping term -> weight, got {overrides!r}")
            overrides = {}
        for term, weight in overrides.items():
            checks.number(f"reward_weights[{term!r}]", weight, -MAX_REWARD_WEIGHT,
                          MAX_REWARD_WEIGHT)
        checks.raise_if_any("TaskConfig")
        values["reward_weights"] = self.reward_function.weights(self.reward_weights)
        for name, value in values.items():  # frozen: normalise through object.__setattr__
            object.__setattr__(self, name, value)

    @property
    def reward_function(self) -> RewardFunction:
        return REWARD_FUNCTIONS[self.reward]
