"""Training only: no success bonus for a robot that reached its target without following
its path.

``success`` (and so SUR-Obstacles-v1's ``reached`` bonus) asks only that the target be
reached, and with discounting an early arrival is worth much more than a late one: PPO
learned to swim straight to the target wherever the path bends back towards it
(``pool_tracking``'s U, ``case1_tracking``; ``path_coverage`` 0.12-0.48, docs/evaluation.md).
The gate follows each robot with a bead on its path: the bead moves on to the nearest path
point at most ``window_m`` of arc ahead of it whenever the robot is within ``radius_m`` of
that point, and never back. A robot that reaches the target with its bead short of the
path's end (it left out more than ``window_m`` of path at a stretch, more than a detour
round an obstacle takes) gets the episode's ``reached`` reward term taken away again.
The env's reward, and every report, is unchanged; the held-out evaluation during
training and the logged episode returns (``VecMonitor``, below this wrapper) are the
env's own.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from sur_gym.path import cumulative_length
from sur_gym.sb3 import SURVecEnv


def advance_beads(bead_m: np.ndarray, position_m: np.ndarray, start_m: np.ndarray,
                  end_m: np.ndarray, arc0_m: np.ndarray, window_m: float,
                  radius_m: float) -> np.ndarray:
    """The beads [n] (arc length, m) after one step. ``start_m``/``end_m`` [n, S, 3]: each
    robot's path segments (padding: zero-length segments past the end, at arc0 = inf);
    ``arc0_m`` [n, S]: the arc length at each segment's start. The new bead is the arc of
    the point nearest the robot within [bead, bead + window_m] of arc, if the robot lies
    within ``radius_m`` of it, and never smaller than the old bead."""
    seg = end_m - start_m
    length = np.linalg.norm(seg, axis=2)
    # the part of each segment inside the window, as parameters [lo, hi] along it
    lo = np.clip((bead_m[:, None] - arc0_m) / np.maximum(length, 1e-12), 0.0, 1.0)
    hi = np.clip((bead_m[:, None] + window_m - arc0_m) / np.maximum(length, 1e-12), 0.0, 1.0)
    inside = (arc0_m + length >= bead_m[:, None]) & (arc0_m <= bead_m[:, None] + window_m)
    rel = position_m[:, None, :] - start_m
    t = np.einsum("nsi,nsi->ns", rel, seg) / np.maximum(length**2, 1e-24)
    t = np.clip(t, lo, hi)
    dist = np.linalg.norm(rel - t[..., None] * seg, axis=2)
    dist = np.where(inside, dist, np.inf)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(bead_m))
    arc = arc0_m[rows, best] + t[rows, best] * length[rows, best]
    near = dist[rows, best] <= radius_m
    return np.where(near, np.maximum(bead_m, arc), bead_m)


class PathGate(VecEnvWrapper):
    """Takes the ``reached`` reward term back from an episode whose robot reached its
    target with its bead (module docstring) more than ``end_tolerance_m`` short of the
    path's end. ``gated`` counts those episodes, ``episodes`` all that ended."""

    def __init__(self, venv, window_m: float = 4.0, radius_m: float = 1.0,
                 end_tolerance_m: float = 0.3):
        super().__init__(venv)
        if min(window_m, radius_m, end_tolerance_m) <= 0:
            raise ValueError("path_gate: window_m, radius_m and end_tolerance_m must be > 0")
        self.window_m, self.radius_m = float(window_m), float(radius_m)
        self.end_tolerance_m = float(end_tolerance_m)
        self.base = venv.unwrapped  # SB3's innermost env: the vector env's own infos
        if not isinstance(self.base, SURVecEnv):
            raise TypeError(f"path_gate needs a SURVecEnv below it, got {type(self.base)}")
        self.gated = 0
        self.episodes = 0

    def _load_paths(self, robots: np.ndarray) -> None:
        """Each robot's path (of the episode it runs now) into the padded segment arrays."""
        for i in robots:
            wps = np.asarray(self.base.venv.world.scenarios[i].robots[0].path_m, dtype=float)
            n = len(wps) - 1
            if n > self.start.shape[1]:  # a longer path than any before: grow the arrays
                grow = n - self.start.shape[1]
                pad = np.zeros((self.num_envs, grow, 3))
                self.start = np.concatenate([self.start, pad], axis=1)
                self.end = np.concatenate([self.end, pad], axis=1)
                self.arc0 = np.concatenate([self.arc0, np.full((self.num_envs, grow), np.inf)],
                                           axis=1)
            cum = cumulative_length(wps)
            self.start[i], self.end[i], self.arc0[i] = 0.0, 0.0, np.inf
            self.start[i, :n], self.end[i, :n], self.arc0[i, :n] = wps[:-1], wps[1:], cum[:-1]
            self.length[i] = cum[-1]
            self.bead[i] = 0.0

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        n = self.num_envs
        self.start, self.end = np.zeros((n, 1, 3)), np.zeros((n, 1, 3))
        self.arc0 = np.full((n, 1), np.inf)
        self.length, self.bead = np.zeros(n), np.zeros(n)
        self._load_paths(np.arange(n))
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        raw = self.base.last_infos
        position = np.array(raw["position"], dtype=float)
        ended = np.flatnonzero(dones)
        if len(ended):
            final = raw["final_info"]
            position[ended] = final["position"][ended]
        self.bead = advance_beads(self.bead, position, self.start, self.end, self.arc0,
                                  self.window_m, self.radius_m)
        if len(ended):
            reached = np.asarray(final["reached"], dtype=bool)[ended]
            short = self.bead[ended] < self.length[ended] - self.end_tolerance_m
            gate = ended[reached & short]
            if len(gate):
                bonus = np.asarray(final["reward_terms"]["reached"], dtype=float)[gate]
                rewards = rewards.copy()
                rewards[gate] -= bonus.astype(rewards.dtype)
            self.gated += len(gate)
            self.episodes += len(ended)
            self._load_paths(ended)
        return obs, rewards, dones, infos
