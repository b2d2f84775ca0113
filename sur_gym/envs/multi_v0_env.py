"""sur_multi_v0: several SURs in one world, a PettingZoo ``ParallelEnv``.

## Description
N spherical underwater robots share one scene. Each follows its own reference path
(``scenario.robots[j].path_m``) to its own target and avoids the static and moving
obstacles of the scene and the other robots, which it perceives only through its
forward range sensor (a robot is a sphere of the hull radius to the others' sensors and
for collisions). It is the multi-robot face of the same batched core as
``SUR-Obstacles-v0`` (:class:`sur_gym.world.World`, robots of one scene as one group):
one kernel call steps every live robot.

## Agents
``possible_agents = ["sur_0", ..., "sur_{N-1}"]``: agent ``sur_j`` is
``scenario.robots[j]`` (its scenario name is in ``info["robot"]``). An agent that
collides or reaches its target is terminated and leaves ``agents`` (PettingZoo issue
#513); one that runs out of time is truncated and leaves too. **A robot that left stays
where it is, as a static obstacle to the others** (it is simply no longer integrated):
a robot that arrived waits at its target, one that collided stays where it hit.

## Action Space
Per agent the single env's ``Box(-1, 1, (3,), float32)``: [surge, yaw, pitch]
(saturated at +-1 like a thruster). ``step`` needs an action for every agent in
``agents``; an unknown agent name, a missing live agent, a NaN/infinite value or a wrong
shape raise ``ValueError`` naming the agent. Actions for agents that already left are
ignored (some wrappers keep sending them).

## Observation Space
Per agent the single env's observation (:func:`sur_gym.envs.sur_obstacles_v0.
observation_space`, ``27 + n_beams`` floats, layout in ``env.obs_layout``). The other
robots appear only in the sensor ranges.

## Rewards
Per agent the single env's reward, from the world's per-robot reward terms
(``info["reward_terms"]`` sums to it). Hitting another robot is a collision like any
other (both robots of the pair get the collision penalty).

## Episode End
Per agent as in the single env: terminated on collision or on reaching the target,
truncated at the scenario's ``time_limit_s`` or after ``max_cycles`` steps (if given).
The episode is over when ``agents`` is empty.

## Arguments
``parallel_env(scenario="multi_crossing", render_mode=None, max_cycles=None,
sensor=None, params=None, render_agent=None, dt_s=0.1, substeps=1, lookahead_m=1.0,
reward_weights=None, safety_band_m=0.1, cost_margin_m=0.05)`` (the keywords after
``render_agent`` are the fields of :class:`sur_gym.task.TaskConfig`);
``scenario`` is anything :func:`sur_gym.scenarios.scenario_source` accepts (a shipped
multi-robot name, a file, ``"procedural-multi[<n>]-<level>[@<seed>]"``, ...).
``reset(seed=..., options={"scenario": ...})`` (same number of robots).

## Version History
* v0: initial release.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numba
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from sur_gym import world as world_mod
from sur_gym.checks import whole_number
from sur_gym.envs.common import (
    ACTION_SIZE,
    MAX_ROBOTS,
    SURTask,
    check_actions,
    observation_space,
)
from sur_gym.parameters import SURParams
from sur_gym.scenarios import ScenarioError, robots_per_episode, scenario_source
from sur_gym.sensor import SensorConfig

DEFAULT_SCENARIO = "multi_crossing"
MAX_CYCLES = 10**9


def agent_names(n: int) -> list[str]:
    return [f"sur_{j}" for j in range(n)]


@numba.njit(cache=True)
def _separations(state, n_worlds, n_robots, hull, out):
    """Hull-surface distance of every robot to the nearest other robot of its world."""
    for w in range(n_worlds):
        base = w * n_robots
        for a in range(n_robots):
            best = np.inf
            i = base + a
            for b in range(n_robots):
                if b != a:
                    j = base + b
                    d = ((state[i, 0] - state[j, 0]) ** 2 + (state[i, 1] - state[j, 1]) ** 2
                         + (state[i, 2] - state[j, 2]) ** 2)
                    best = min(best, d)
            out[i] = np.sqrt(best) - 2.0 * hull


def _all_real(actions: Mapping[str, Any], agents: list[str]) -> bool:
    """Whether every agent's action is an array of real numbers (bools and complex
    numbers are refused, not converted; dtype only, the cheap part of the full check)."""
    for a in agents:
        kind = getattr(actions[a], "dtype", None)
        if kind is None or kind.kind not in "fiu":
            return False
    return True


class MultiRobotCore(SURTask):
    """``n_worlds`` independent worlds of ``n_robots`` robots each, in one
    :class:`~sur_gym.world.World`: world ``w`` is the group of robots
    ``w * n_robots .. (w + 1) * n_robots - 1``. The parallel env uses one world, the
    SB3 adapter (``train/multi.py``) and :func:`evaluate`-style batch runs several.

    ``live[i]`` is True while robot ``i``'s episode runs; a robot that is not live is
    not integrated (it stays in place, an obstacle to its group) and not observed."""

    single_robot = False  # several robots per scene are the point here

    def __init__(self, n_worlds: int = 1, scenario: Any = DEFAULT_SCENARIO,
                 sensor: SensorConfig | dict | None = None, *, params: SURParams | None = None,
                 **task_settings: Any):
        self.n_worlds = whole_number("n_worlds", n_worlds, 1, MAX_ROBOTS)
        source = scenario_source(scenario)
        self.n_robots = robots_per_episode(source)
        self.n = self.n_worlds * self.n_robots
        self.init_task(self.n, source, sensor, params, **task_settings)
        self.hull_radius_m = self.params.hull_radius_m
        self.live = np.zeros(self.n, dtype=np.bool_)
        self.scenarios: list[Any] = [None] * self.n_worlds
        self.separation = np.full(self.n, np.inf)
        self._zero_actions = np.zeros((self.n, ACTION_SIZE))

    def rows(self, w: int) -> slice:
        return slice(w * self.n_robots, (w + 1) * self.n_robots)

    def set_source(self, scenario: Any) -> None:
        source = scenario_source(scenario)
        n = robots_per_episode(source)
        if n != self.n_robots:
            raise ScenarioError(f"scenario {source.name!r} has {n} robots; this env was built "
                                f"for {self.n_robots} (make a new env for another count)")
        self.source = source

    def load(self, w: int, rng: np.random.Generator, observe: bool = True) -> Any:
        """A new episode in world ``w``: scenario drawn from ``rng``, then the robots'
        uncertainties and noise streams (as the single env does)."""
        scenario = self.source.sample(rng)
        if len(scenario.robots) != self.n_robots:
            raise ScenarioError(f"scenario {scenario.name!r} has {len(scenario.robots)} "
                                f"robots; this env was built for {self.n_robots}")
        rows = self.rows(w)
        self.world.load(range(rows.start, rows.stop), scenario, rng, observe=observe)
        self.live[rows] = True
        self.scenarios[w] = scenario
        return scenario

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance the live robots; returns (rewards, terminated, truncated) for every
        robot (meaningful for the robots that were live)."""
        w = self.world
        w.step(actions, self.live)
        rewards = w.metrics[:, world_mod.M_REWARD]
        terminated, truncated = (flags.copy() for flags in w.outcome())
        self.update_separation()
        return rewards, terminated, truncated

    def update_separation(self) -> np.ndarray:
        """Hull-surface to hull-surface distance of each robot to its nearest peer (inf
        for a robot alone)."""
        _separations(self.world.state, self.n_worlds, self.n_robots, self.hull_radius_m,
                     self.separation)
        return self.separation

    def info(self, i: int) -> dict[str, Any]:
        """The single env's info for robot ``i`` plus the multi-robot keys: ``robot``
        (its scenario name), ``min_separation_m`` (hull surface to the nearest other
        robot's hull) and ``robot_collision`` (a collision with another robot)."""
        info = self.info_row(i)
        sep = float(self.separation[i])
        info["robot"] = self.scenarios[i // self.n_robots].robots[i % self.n_robots].name
        info["min_separation_m"] = sep
        info["robot_collision"] = bool(info["collision"] and sep < 0.0)
        return info


class SURMultiParallelEnv(ParallelEnv):
    """PettingZoo ``ParallelEnv`` of several SURs in one world (see the module docstring)."""

    metadata = {"name": "sur_multi_v0", "render_modes": ["human", "rgb_array"],
                "is_parallelizable": True, "render_fps": 10}

    def __init__(self, scenario: Any = DEFAULT_SCENARIO, render_mode: str | None = None,
                 max_cycles: int | None = None, sensor: SensorConfig | dict | None = None, *,
                 params: SURParams | None = None, render_agent: str | None = None,
                 **task_settings: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} not in {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.max_cycles = (None if max_cycles is None
                           else whole_number("max_cycles", max_cycles, 1, MAX_CYCLES))
        self.core = MultiRobotCore(1, scenario, sensor, params=params, **task_settings)
        self.world = self.core.world
        self.obs_layout = self.core.obs_layout
        n = self.core.n_robots
        self.possible_agents = agent_names(n)
        self.agents: list[str] = []
        self._index = {a: j for j, a in enumerate(self.possible_agents)}
        nb = self.core.sensor_config.n_beams
        self.observation_spaces = {a: observation_space(nb) for a in self.possible_agents}
        self.action_spaces = {a: spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
                              for a in self.possible_agents}
        dim = world_mod.observation_size(nb)
        self.state_space = spaces.Box(-np.inf, np.inf, (n * (dim + 4),), dtype=np.float32)
        if render_agent is not None and render_agent not in self._index:
            raise ValueError(f"render_agent {render_agent!r} is not one of {self.possible_agents}")
        self.render_agent = render_agent or self.possible_agents[0]
        self.np_random: np.random.Generator | None = None
        self.np_random_seed: int | None = None
        self._cycles = 0
        self._actions = np.zeros((n, ACTION_SIZE))
        self._renderer = None
        self._trails: list[list[np.ndarray]] = [[] for _ in range(n)]

    # ----- spaces -----------------------------------------------------------------------
    def _check_agent(self, agent: str) -> str:
        if agent not in self._index:
            raise ValueError(f"unknown agent {agent!r}; possible agents: {self.possible_agents}")
        return agent

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[self._check_agent(agent)]

    @property
    def scenario(self):
        """The scenario of the current episode."""
        return self.core.scenarios[0]

    # ----- episode ----------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None or self.np_random is None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        options = dict(options or {})
        if "scenario" in options:
            self.core.set_source(options.pop("scenario"))
        if options:  # PettingZoo's own API test passes an arbitrary option
            warnings.warn(f"sur_multi_v0: ignoring unknown reset options {sorted(options)} "
                          "(known: ['scenario'])", stacklevel=2)
        self.core.load(0, self.np_random)
        self.core.update_separation()
        self.agents = list(self.possible_agents)
        self._cycles = 0
        obs = {a: self.world.obs[j].copy() for j, a in enumerate(self.agents)}
        infos = {a: self.core.info(j) for j, a in enumerate(self.agents)}
        if self.render_mode is not None:
            self._trails = [[self.world.position(j)] for j in range(self.core.n_robots)]
            if self.render_mode == "human":
                self.render()
        return obs, infos

    def _gather_actions(self, actions: Any) -> np.ndarray:
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict agent -> action, got "
                            f"{type(actions).__name__}")
        unknown = [a for a in actions if a not in self._index]
        if unknown:
            raise ValueError(f"unknown agent(s) {unknown} in actions; possible agents: "
                             f"{self.possible_agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for live agent(s) {missing}; every agent in "
                             f"env.agents needs one")
        acts = self._actions
        acts[:] = 0.0
        rows = [self._index[a] for a in self.agents]
        batch = None
        if _all_real(actions, self.agents):  # the common case: one conversion, one check
            try:
                batch = np.asarray([actions[a] for a in self.agents], dtype=np.float64)
            except ValueError:  # ragged shapes
                pass
        if (batch is None or batch.shape != (len(rows), ACTION_SIZE)
                or not np.isfinite(batch.sum())):
            # find the culprit and name it; each one passed its check: stack the checked
            batch = np.concatenate([self._checked(a, actions[a]) for a in self.agents])
        acts[rows] = batch
        return acts

    @staticmethod
    def _checked(agent: str, action: Any) -> np.ndarray:
        try:
            return check_actions(action, 1, single=True)
        except ValueError as err:
            raise ValueError(f"agent {agent!r}: {err}") from None

    def step(self, actions: dict[str, Any]):
        if self.np_random is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("every agent has left the episode; call reset()")
        acts = self._gather_actions(actions)
        rewards_all, terminated_all, truncated_all = self.core.step(acts)
        self._cycles += 1
        out_of_cycles = self.max_cycles is not None and self._cycles >= self.max_cycles
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        w = self.world
        for a in self.agents:
            j = self._index[a]
            obs[a] = w.obs[j].copy()
            rewards[a] = float(rewards_all[j])
            term = bool(terminated_all[j])
            terms[a] = term
            truncs[a] = (not term) and (bool(truncated_all[j]) or out_of_cycles)
            infos[a] = self.core.info(j)
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        live = self.core.live
        live[:] = False
        for a in self.agents:
            live[self._index[a]] = True
        if self.render_mode is not None:
            for j in range(self.core.n_robots):
                self._trails[j].append(w.position(j))
            if self.render_mode == "human":
                self.render()
        return obs, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        """Global state for centralised critics: per robot its (last) observation, its
        world position and whether it is still live, concatenated."""
        w = self.world
        return np.concatenate([w.obs, w.state[:, 0:3].astype(np.float32),
                               self.core.live[:, None].astype(np.float32)], axis=1).ravel()

    # ----- rendering --------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            warnings.warn("render() called without a render_mode; pass render_mode= to "
                          "parallel_env()", stacklevel=2)
            return None
        if self.np_random is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            self._renderer = MultiRenderer(self.render_mode)
        trails = [np.asarray(t) for t in self._trails]
        return self._renderer.draw_multi(self.world, range(self.core.n_robots),
                                         self._index[self.render_agent], trails)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __str__(self) -> str:
        return self.metadata["name"]


def _renderer_base():
    from sur_gym.render import Renderer

    return Renderer


class MultiRenderer:
    """The single env's :class:`sur_gym.render.Renderer` (the focus robot's scene, the
    other robots as purple hulls), with every other robot's reference path, trail and
    target overlaid."""

    def __init__(self, mode: str):
        self.base = _renderer_base()(mode)
        self.mode = mode

    def draw_multi(self, world, robots, focus: int, trails: list[np.ndarray]):
        base = self.base
        frame = base.draw(world, focus, trails[focus] if len(trails[focus]) > 1 else None)
        colours = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
        robots = list(robots)
        b = world.bounds[focus]
        # open axes (no wall there) are widened to show every robot and its path
        points = np.vstack([world.state[robots, 0:3]] + [
            np.asarray(world.scenarios[i].robots[int(world.robot_index[i])].path_m)
            for i in robots])
        for ax, (a, c) in ((base.ax_top, (0, 1)), (base.ax_side, (0, 2))):
            for k, setter, getter in ((a, ax.set_xlim, ax.get_xlim),
                                      (c, ax.set_ylim, ax.get_ylim)):
                if not (np.isfinite(b[k]) and np.isfinite(b[3 + k])):
                    lo, hi = getter()
                    setter(min(lo, points[:, k].min() - 1.0), max(hi, points[:, k].max() + 1.0))
        for k, i in enumerate(r for r in robots if r != focus):
            colour = colours[k % len(colours)]
            scenario = world.scenarios[i]
            wps = np.asarray(scenario.robots[int(world.robot_index[i])].path_m)
            for ax, (a, c) in ((base.ax_top, (0, 1)), (base.ax_side, (0, 2))):
                ax.plot(wps[:, a], wps[:, c], ":", color=colour, lw=1.0)
                ax.plot(wps[-1, a], wps[-1, c], "*", color=colour, ms=9)
                trail = trails[i]
                if len(trail) > 1:
                    ax.plot(trail[:, a], trail[:, c], color=colour, lw=1.0)
                ax.annotate(str(int(world.robot_index[i])),
                            (world.state[i, a], world.state[i, c]), ha="center",
                            va="center", fontsize=7, color="white")
        if self.mode == "rgb_array":
            base.canvas.draw()
            return np.asarray(base.canvas.buffer_rgba())[..., :3].copy()
        base.canvas.draw_idle()
        base.canvas.flush_events()
        return frame

    def close(self):
        self.base.close()
