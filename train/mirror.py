"""Training side of the mirror-equivariant policy (``mirror: true`` in the YAML;
:mod:`policies.mirror`): the observation statistics keep a zero mean in the entries a
reflection negates, so that negating them in normalised space is the reflection of the
raw observation; with ``tie_break: true`` every robot also sees a coin for its episode
(:func:`coin_wrapper`); with ``echo_memory`` the point map's features follow (their y
offsets are among the negated entries)."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd

from policies.mirror import input_reflection_signs


class ReflectedRunningMeanStd(RunningMeanStd):
    """``RunningMeanStd`` whose mean stays 0 in the ``odd`` entries. Under a training
    distribution that holds every layout's mirror image as often as the layout, their
    running mean tends to 0 anyway; this makes it exact at every step."""

    def __init__(self, odd: np.ndarray, base: RunningMeanStd):
        super().__init__(shape=base.mean.shape)
        self.odd = np.asarray(odd, dtype=bool)
        self.mean, self.var, self.count = base.mean.copy(), base.var.copy(), base.count
        self.mean[self.odd] = 0.0

    def update_from_moments(self, batch_mean, batch_var, batch_count) -> None:
        super().update_from_moments(batch_mean, batch_var, batch_count)
        self.mean[self.odd] = 0.0


def reflect_statistics(normalized, tie_break: bool = False, memory_points: int = 0) -> None:
    """Give a fresh ``VecNormalize`` statistics whose mean stays 0 where a reflection
    negates the input (with ``tie_break`` the coin after the observation too, with
    ``memory_points`` each memory point's y offset after that:
    :func:`policies.mirror.input_layout`)."""
    odd = input_reflection_signs(int(normalized.obs_rms.mean.shape[0]), tie_break,
                                 memory_points) < 0
    normalized.obs_rms = ReflectedRunningMeanStd(odd, normalized.obs_rms)


def coin_wrapper(venv, seed: int):
    """``venv`` with one more input per robot: a fair coin (+-1) drawn when its episode
    starts and kept to the end (:class:`train.vec_env.AppendedInputsWrapper`; the
    terminal observation carries the ended episode's coin)."""
    from train.vec_env import AppendedInputsWrapper

    rng = np.random.default_rng([int(seed), 0x7C01])
    coins = np.zeros((venv.num_envs, 1))

    def restart(obs, mask):
        coins[mask, 0] = rng.choice([-1.0, 1.0], size=int(np.count_nonzero(mask)))

    return AppendedInputsWrapper(venv, 1, restart, lambda obs: coins.copy(), bound=1.0)
