"""An obstacle memory for learned agents: the sonar point map as extra policy inputs.

The robot's one forward beam sees an obstacle only while the nose points at it. SMC-APF
remembers what it has seen (:class:`baselines.sonar_memory.SonarMemory`, a point map in the
target-fixed frame built from the observation alone); a memoryless network cannot, and
the PPO agent trained without one learned to pirouette so that its beam sweeps round.

:class:`EchoMemoryFeatures` runs the same point map for a batch of robots and gives the
``points`` nearest remembered points (horizontal distance) as features: each point's
offset from the robot in the body frame (m, x forward, y port, z up) and a 1/0 flag
(0 and a zero offset for an empty slot). Nothing beyond the observation is used, so an
agent with this memory knows what SMC-APF knows (docs/baselines.md).

:class:`train.memory.EchoMemoryWrapper` appends the features to a training ``VecEnv``'s
observations (below ``VecNormalize``, which then normalises them too);
:class:`policies.agents.SB3Policy` runs its own copy when acting, so an exported agent
sees what it saw in training.
"""

from __future__ import annotations

import numpy as np

from baselines.common import decode, reset_mask, sensor_geometry
from baselines.sonar_memory import SonarMemory
from sur_gym.sensor import SensorConfig
from sur_gym.world import observation_layout

FEATURES_PER_POINT = 4  # body-frame offset (3) and a valid flag
#: one point's features in the mirror image (across the robot's vertical x-z plane, as
#: :mod:`sur_gym.symmetry`): the port offset y changes sign; x forward, z up and the flag
#: stay (tests/test_mirror_memory.py checks it on an episode and its mirror image)
POINT_REFLECTION_SIGNS = (1.0, -1.0, 1.0, 1.0)


class EchoMemoryFeatures:
    """Per-robot sonar point maps and the features of their nearest points."""

    def __init__(self, points: int, n_beams: int = 1, dt_s: float = 0.1,
                 sensor: SensorConfig | None = None):
        if points < 1:
            raise ValueError(f"points must be >= 1, got {points}")
        self.points = int(points)
        self.layout = observation_layout(n_beams)
        self.obs_dim = self.layout["sensor_range"].stop
        self.geometry = sensor_geometry(sensor or SensorConfig())
        self.memory = SonarMemory(self.geometry, dt_s=dt_s)
        self.n = -1
        self.size = self.points * FEATURES_PER_POINT

    def field(self, obs: np.ndarray, name: str) -> np.ndarray:  # for baselines.common.decode
        return obs[:, self.layout[name]]

    def _fit(self, n: int) -> None:
        if n != self.n:
            self.n = n
            self.memory.resize(n)
            self.memory.reset(np.ones(n, dtype=bool))

    def reset(self, mask=None, n: int | None = None) -> None:
        """Forget the maps of the robots in ``mask`` (default: all)."""
        if n is not None:
            self._fit(n)
        self.memory.reset(reset_mask(mask, self.n))

    def update(self, obs: np.ndarray) -> np.ndarray:
        """Fold one observation batch [n, obs_dim] into the maps; the features [n, size]."""
        obs = np.asarray(obs, dtype=np.float64)
        self._fit(len(obs))
        dec = decode(self, obs, self.geometry["max_range"])
        self.memory.update(dec)
        mem = self.memory
        offset_w = mem.pts - dec.pos[:, None, :]  # [n, capacity, 3]
        dist = np.where(mem.valid, np.hypot(offset_w[..., 0], offset_w[..., 1]), np.inf)
        nearest = np.argsort(dist, axis=1)[:, :self.points]
        rows = np.arange(len(obs))[:, None]
        chosen = offset_w[rows, nearest]  # [n, points, 3]
        valid = np.isfinite(dist[rows, nearest])
        body = np.einsum("nji,nkj->nki", dec.rot, chosen)  # R^T offset
        out = np.concatenate([np.where(valid[..., None], body, 0.0), valid[..., None]], axis=2)
        return out.reshape(len(obs), self.size).astype(np.float32)
