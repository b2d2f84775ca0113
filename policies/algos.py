"""The algorithm registry: one table from an RL algorithm's name to its classes.

As RL Zoo's ``ALGOS``: ``sur-train`` (``--algo``), agent loading (the card's ``algo``,
an SB3 ``.zip``'s policy class), imitation and shipping all read :data:`ALGOS`, so a new
algorithm is one :class:`Algorithm` entry here plus its ``train/hyperparams/<name>.yml``
(sb3-contrib's RecurrentPPO came so, as ``ppo_lstm``). Classes are named by import path
and imported on first use: importing this module does not import torch.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any


@dataclasses.dataclass(frozen=True)
class Algorithm:
    """One RL algorithm: ``model`` and ``policy`` are ``"module:Class"`` paths of the SB3
    model class and of the policy class its saved weights belong to (an exported agent is
    rebuilt from the latter); ``on_policy`` says whether it learns from rollouts (PPO) or
    from a replay buffer (SAC), which decides checkpointing of the buffer and how
    demonstrations are fed to it; ``recurrent`` that the policy carries a hidden state from
    step to step (RecurrentPPO's LSTM: ``predict`` takes ``state`` and ``episode_start``),
    so that options assuming a feed-forward policy are refused (:mod:`train.config`) and an
    exported agent keeps a state per robot (:class:`policies.agents.SB3Policy`)."""

    name: str
    model: str
    policy: str
    on_policy: bool
    recurrent: bool = False

    @staticmethod
    def _load(path: str) -> Any:
        module, _, attr = path.partition(":")
        return getattr(importlib.import_module(module), attr)

    def model_class(self) -> Any:
        return self._load(self.model)

    def policy_class(self) -> Any:
        return self._load(self.policy)


ALGOS: dict[str, Algorithm] = {a.name: a for a in (
    Algorithm("ppo", "stable_baselines3:PPO",
              "stable_baselines3.common.policies:ActorCriticPolicy", on_policy=True),
    Algorithm("sac", "stable_baselines3:SAC", "stable_baselines3.sac.policies:SACPolicy",
              on_policy=False),
    # RL Zoo's name for sb3-contrib's RecurrentPPO: PPO with an LSTM, a learned memory
    Algorithm("ppo_lstm", "sb3_contrib:RecurrentPPO",
              "sb3_contrib.common.recurrent.policies:RecurrentActorCriticPolicy",
              on_policy=True, recurrent=True),
)}


class UnknownAlgorithm(ValueError):
    """An algorithm name (or a saved model's class) that is not in :data:`ALGOS`."""


def algorithm(name: str) -> Algorithm:
    """The registry entry ``name``, or an :class:`UnknownAlgorithm` listing the known."""
    try:
        return ALGOS[str(name).lower()]
    except KeyError:
        raise UnknownAlgorithm(f"unknown algorithm {name!r}; known: {sorted(ALGOS)}") from None


def algorithm_of_saved_policy(module: str) -> Algorithm:
    """The entry whose policy class lives in ``module``: how an SB3 ``.zip`` says what it
    holds (``data["policy_class"]["__module__"]``), e.g. PPO's ``MlpPolicy`` is
    ``stable_baselines3.common.policies.ActorCriticPolicy``. Two entries sharing a policy
    module (A2C and PPO would) cannot be told apart this way; the run's ``agent_io.json``
    names the algorithm for that."""
    matches = [a for a in ALGOS.values() if a.policy.partition(":")[0] == module]
    if len(matches) != 1:
        raise UnknownAlgorithm(f"cannot tell the algorithm of a model whose policy class is "
                               f"in {module!r} (known: {sorted(ALGOS)})")
    return matches[0]


def algorithm_of_model(model) -> Algorithm:
    """The entry of a live SB3 model, by its class (RecurrentPPO is ``ppo_lstm``)."""
    name = type(model).__name__
    matches = [a for a in ALGOS.values() if a.model.partition(":")[2] == name]
    if len(matches) != 1:
        raise UnknownAlgorithm(f"no algorithm entry for a {name} model (known: "
                               f"{sorted(ALGOS)})")
    return matches[0]
