"""Residual agents in training: :class:`ResidualWrapper` makes a training ``VecEnv``'s
actions corrections to a classical controller's (:class:`policies.residual.ResidualBase`)
and appends that controller's action to its observations."""

from __future__ import annotations

import numpy as np

from policies.residual import ACTION_DIM, ResidualBase
from train.vec_env import AppendedInputsWrapper


class ResidualWrapper(AppendedInputsWrapper):
    """A training ``VecEnv`` whose actions are corrections to ``base``'s and whose
    observations end with ``base``'s action. A robot's controller starts afresh when its
    episode ends; the terminal observation carries the base action of the step before
    (the controller is not stepped on it)."""

    def __init__(self, venv, base: str, scale: float, config: dict | None = None):
        self.base = ResidualBase(base, scale, config)
        super().__init__(venv, ACTION_DIM, self.base.reset, self.base.act, bound=1.0)

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.base.combine(self.last, actions))
