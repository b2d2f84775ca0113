"""A PPO policy that is mirror-equivariant by construction.

Every plain PPO seed we trained prefers one side: it succeeds on a layout or on its
mirror image, rarely on both (docs/training.md, Results, ninth session). The task itself
is symmetric (:mod:`sur_gym.symmetry`). :class:`MirrorActorCriticPolicy` builds the
symmetry into the network: with R the observation's reflection (sign flips) and S the
action's, the Gaussian mean is ``(g(o) + S g(R o)) / 2`` and the value
``(v(o) + v(R o)) / 2`` for any networks g and v, so the policy of a mirror image is the
mirror image of the policy, exactly. The absolute heading (sin and cos of psi) is
withheld from both networks: it is a world quantity whose reflection depends on the
mirror plane, and the path and target are in the body frame anyway.

The reflection acts on the normalised observation. It equals the reflection of the raw
one when the normaliser's mean is zero in the entries that change sign: training keeps it
so (:class:`ReflectedRunningMeanStd`, train/run.py), and the exported statistics carry
it. A symmetric policy cannot break an exact tie (an obstacle dead ahead with everything
else symmetric: it drives straight, or stops); its previous action, one of its inputs, is
what lets it keep a side once it has turned. With ``tie_break`` the network also sees a
coin, +-1 per episode, as one more input after the observation, which the reflection
negates: the policy stays equivariant in (observation, coin), and in an exact tie the
coin says which side; :func:`fold_coin` is the exported agent's.

With ``canonical`` (and ``tie_break``) one pass replaces the two: the network sees the
observation reflected into the coin's frame (``R o`` when the coin is -1, ``o`` when it is
+1, the coin then always +1), and for a coin of -1 its mean is reflected back
(``S g(R o)``), its value taken as it is. The policy is equivariant in (observation, coin)
exactly as the two-pass one, and no less general: an equivariant policy is fixed by what
it does for the coin +1, which is what g learns. Half the arithmetic per step and per
update.

With ``memory_points`` k > 0 (``echo_memory: k``, :mod:`policies.memory`) the network also
sees the k nearest points of the sonar point map, 4 numbers each (body-frame offset x, y,
z and a valid flag), whose reflection negates each point's y
(:data:`policies.memory.POINT_REFLECTION_SIGNS`). The network's input is laid out as the
training env appends it (train/run.py ``_with_inputs``) and the exported agent builds it
(:class:`policies.agents.SB3Policy`): ``[observation | coin (tie_break) | memory
features]`` (:func:`input_layout`).
"""

from __future__ import annotations

import numpy as np

from policies.memory import FEATURES_PER_POINT, POINT_REFLECTION_SIGNS
from sur_gym.symmetry import ACTION_REFLECTION_SIGNS, heading_entries, observation_reflection_signs
from sur_gym.world import OBS_BASE_SIZE, observation_size


def input_layout(obs_dim: int, tie_break: bool = False, memory_points: int = 0
                 ) -> dict[str, slice | int]:
    """Where the parts of a mirror network's input of size ``obs_dim`` lie: ``n_beams``,
    and the slices ``observation``, ``coin`` (empty without ``tie_break``) and ``memory``
    (``memory_points`` points of :data:`~policies.memory.FEATURES_PER_POINT` features,
    empty for 0), in this order. A size that is not such an input (residual or stacked
    inputs have no reflection defined here) is a ``ValueError``."""
    coins, points = int(tie_break), int(memory_points)
    memory = points * FEATURES_PER_POINT
    n_beams = obs_dim - coins - memory - OBS_BASE_SIZE
    if points < 0 or n_beams < 1 or observation_size(n_beams) + coins + memory != obs_dim:
        parts = ["the plain observation", *(["a coin"] if coins else []),
                 *([f"{points} memory points ({memory} features)"] if points else [])]
        raise ValueError(f"a mirror-equivariant policy takes {', '.join(parts)}, got "
                         f"{obs_dim} inputs")
    size = observation_size(n_beams)
    return {"n_beams": n_beams, "observation": slice(0, size),
            "coin": slice(size, size + coins),
            "memory": slice(size + coins, size + coins + memory)}


def input_reflection_signs(obs_dim: int, tie_break: bool = False,
                           memory_points: int = 0) -> np.ndarray:
    """[obs_dim] +-1: the reflection of the network's input, part by part of
    :func:`input_layout`: the observation's
    (:func:`sur_gym.symmetry.observation_reflection_signs`), the coin's (-1) and each
    memory point's (:data:`policies.memory.POINT_REFLECTION_SIGNS`: y negated)."""
    layout = input_layout(obs_dim, tie_break, memory_points)
    signs = np.ones(obs_dim)
    signs[layout["observation"]] = observation_reflection_signs(layout["n_beams"])
    signs[layout["coin"]] = -1.0
    signs[layout["memory"]] = np.tile(POINT_REFLECTION_SIGNS, int(memory_points))
    return signs


def reflection_masks(obs_dim: int, tie_break: bool = False, memory_points: int = 0
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(keep, reflect): multipliers of an input of size ``obs_dim`` for the direct and
    the reflected pass (the heading entries 0 in both)."""
    keep = np.ones(obs_dim)
    keep[heading_entries(input_layout(obs_dim, tie_break, memory_points)["n_beams"])] = 0.0
    return keep, input_reflection_signs(obs_dim, tie_break, memory_points) * keep


#: the exported agent's coin is drawn from this many first observations of an episode
#: (its first action sees the coin 0): the first one alone is the same for every seed
#: wherever nothing in it is noisy (a robot at rest, no echo: case1_tracking), and a coin
#: of that one alone gave every episode of such a layout the same side
COIN_OBSERVATIONS = 2


def fold_coin(obs: np.ndarray, crc: np.ndarray, seen: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One more observation ``obs`` [n, d] folded into each robot's coin: returns (the
    coins [n], +-1 once :data:`COIN_OBSERVATIONS` observations are in, 0 before; the
    running CRC-32s; the observations folded in). The coin is the parity of a CRC-32 of
    the observations' bytes: reproducible (the same episode, the same coin) and fair over
    episodes, and no layout can lean on it: a mirror image, a shifted obstacle, another
    seed give another coin (from the second observation on, the force noise and the
    sensor's own differ from seed to seed)."""
    import zlib

    rows = np.ascontiguousarray(obs, dtype=np.float64)
    crc = np.array([zlib.crc32(row.tobytes(), int(c)) for row, c in zip(rows, crc)],
                   dtype=np.int64)
    seen = np.asarray(seen, dtype=np.int64) + 1
    coins = np.where(seen >= COIN_OBSERVATIONS, np.where(crc & 1, 1.0, -1.0), 0.0)
    return coins, crc, seen


def episode_coin(observations: list[np.ndarray]) -> np.ndarray:
    """The exported agent's coins [n] for robots whose episodes start with
    ``observations`` (a list of [n, d] arrays, the first :data:`COIN_OBSERVATIONS` count):
    :func:`fold_coin` over them."""
    n = len(observations[0])
    coins, crc, seen = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    for obs in observations[:COIN_OBSERVATIONS]:
        coins, crc, seen = fold_coin(obs, crc, seen)
    return coins


def _policy_class():
    import torch as th
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    class MirrorActorCriticPolicy(ActorCriticPolicy):
        """SB3's ``ActorCriticPolicy`` (MlpPolicy) made mirror-equivariant (module
        docstring). Gaussian actions only (no gSDE)."""

        def __init__(self, observation_space, action_space, *args, tie_break: bool = False,
                     canonical: bool = False, memory_points: int = 0, **kwargs):
            super().__init__(observation_space, action_space, *args, **kwargs)
            if not isinstance(self.action_dist, DiagGaussianDistribution):
                raise ValueError("MirrorActorCriticPolicy needs a Gaussian action "
                                 "distribution (use_sde is not supported)")
            if canonical and not tie_break:
                raise ValueError("canonical needs tie_break: the coin says which frame")
            self.tie_break, self.canonical = bool(tie_break), bool(canonical)
            self.memory_points = int(memory_points)
            obs_dim = int(np.prod(observation_space.shape))
            layout = input_layout(obs_dim, self.tie_break, self.memory_points)
            self.coin_index = layout["coin"].start  # read in canonical mode
            keep, reflect = reflection_masks(obs_dim, self.tie_break, self.memory_points)
            self.register_buffer("obs_keep", th.as_tensor(keep, dtype=th.float32))
            self.register_buffer("obs_reflect", th.as_tensor(reflect, dtype=th.float32))
            self.register_buffer("act_reflect",
                                 th.as_tensor(ACTION_REFLECTION_SIGNS, dtype=th.float32))

        def _get_constructor_parameters(self):
            return {**super()._get_constructor_parameters(), "tie_break": self.tie_break,
                    "canonical": self.canonical, "memory_points": self.memory_points}

        def _network(self, inputs):
            features = self.extract_features(inputs)
            if self.share_features_extractor:
                latent_pi, latent_vf = self.mlp_extractor(features)
            else:
                latent_pi = self.mlp_extractor.forward_actor(features[0])
                latent_vf = self.mlp_extractor.forward_critic(features[1])
            return self.action_net(latent_pi), self.value_net(latent_vf)

        def _mean_and_value(self, obs):
            obs = obs.float()
            if self.canonical:
                # the coin (after the observation, before any memory features; normalised
                # with a zero mean, so its sign is kept)
                flip = obs[:, self.coin_index:self.coin_index + 1] < 0
                mean, value = self._network(obs * th.where(flip, self.obs_reflect,
                                                           self.obs_keep))
                return th.where(flip, mean * self.act_reflect, mean), value
            n = obs.shape[0]
            mean, value = self._network(th.cat([obs * self.obs_keep, obs * self.obs_reflect],
                                               dim=0))
            return (0.5 * (mean[:n] + mean[n:] * self.act_reflect),
                    0.5 * (value[:n] + value[n:]))

        def _distribution(self, mean):
            return self.action_dist.proba_distribution(mean, self.log_std)

        def forward(self, obs, deterministic: bool = False):
            mean, values = self._mean_and_value(obs)
            distribution = self._distribution(mean)
            actions = distribution.get_actions(deterministic=deterministic)
            log_prob = distribution.log_prob(actions)
            return actions.reshape((-1, *self.action_space.shape)), values, log_prob

        def evaluate_actions(self, obs, actions):
            mean, values = self._mean_and_value(obs)
            distribution = self._distribution(mean)
            return values, distribution.log_prob(actions), distribution.entropy()

        def get_distribution(self, obs):
            return self._distribution(self._mean_and_value(obs)[0])

        def predict_values(self, obs):
            return self._mean_and_value(obs)[1]

    return MirrorActorCriticPolicy


_CLASS = None


def mirror_policy_class():
    """The class (built on first use, so that importing this module needs no torch)."""
    global _CLASS
    if _CLASS is None:
        _CLASS = _policy_class()
        _CLASS.__module__ = __name__
        _CLASS.__qualname__ = "MirrorActorCriticPolicy"
        globals()["MirrorActorCriticPolicy"] = _CLASS  # importable by name: pickles
    return _CLASS


def __getattr__(name: str):
    if name == "MirrorActorCriticPolicy":
        return mirror_policy_class()
    raise AttributeError(name)
