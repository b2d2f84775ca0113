"""Residual agents: a learned correction added to a classical controller's command.

The robot's action is ``clip(base + scale * clip(correction, -1, 1), -1, 1)``, where
``base`` is the controller's action (by default the paper's SMC-APF) on the same
observation and ``correction`` the network's output. The network also sees ``base`` (three
more inputs, after the observation and any memory features), so it can learn where the
controller's command is worth changing. This is residual policy learning (Silver et al.
2018, "Residual Policy Learning"; Johannink et al. 2019): RL starts from the controller's
behaviour, a zero correction, instead of from nothing. Why here: from scratch, PPO learned
to pirouette so that its one beam sweeps round, and SAC learned to hold still (an agent
that cannot yet avoid obstacles is better off not moving; docs/training.md). The
controller already drives and avoids; RL has to make it better, not discover it.

A residual agent knows what its controller knows (docs/baselines.md: SMC-APF uses the
observation alone) and nothing more. Its results are the controller and the correction
together, and reports name it as such (``ppo-residual``, ``sac-residual``).

:class:`ResidualBase` runs the controller for a batch of robots (its memory follows each
robot's episode); :class:`train.residual.ResidualWrapper` puts it in a training ``VecEnv``
(below ``VecNormalize``, which then normalises the base action like any other input);
:class:`policies.agents.SB3Policy` runs its own copy when acting. A card's ``config``
(dotted paths of the controller's config, ``{"avoidance.side.whole_echo": False}``) pins
the controller as it was when the agent was trained, so that a later change of the
baseline's defaults does not change a shipped agent.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import baselines
from baselines.base import make_configured

ACTION_DIM = 3


def load_base(name: str, config: dict[str, Any] | None = None):
    """The controller ``name`` as a residual base, its default config changed at the
    dotted paths of ``config``, or a ``ValueError`` saying why it cannot be one: not a
    baseline, an unknown config field, or a planner whose reset needs the map (the
    training env passes observations only)."""
    if name not in baselines.known_policies():
        raise ValueError(f"residual.base must be a classical controller "
                         f"({', '.join(baselines.known_policies())}), got {name!r}")
    policy = make_configured(name, config)
    if policy.needs_scenarios:
        raise ValueError(f"residual.base {name!r} needs each robot's scenario at reset; "
                         "choose a controller that acts on the observation alone")
    return policy


class ResidualBase:
    """The controller under a residual agent, for a batch of robots."""

    def __init__(self, base: str, scale: float, config: dict[str, Any] | None = None):
        if not scale > 0:
            raise ValueError(f"residual scale must be > 0, got {scale}")
        self.name = str(base)
        self.scale = float(scale)
        self.config = dict(config or {})
        self.policy = load_base(self.name, self.config)
        self.obs_dim = self.policy.obs_dim

    def seen(self, obs: np.ndarray) -> np.ndarray:
        """The env's observation (without features appended after it)."""
        return np.asarray(obs, dtype=np.float64)[:, :self.obs_dim]

    def reset(self, obs: np.ndarray, mask: np.ndarray | None = None) -> None:
        self.policy.reset(self.seen(obs), mask=mask)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The controller's actions [n, 3] in [-1, 1]; call once per env step."""
        return np.clip(np.asarray(self.policy.act(self.seen(obs)), dtype=np.float64), -1, 1)

    def combine(self, base_action: np.ndarray, correction: np.ndarray) -> np.ndarray:
        correction = np.clip(np.asarray(correction, dtype=np.float64), -1.0, 1.0)
        return np.clip(base_action + self.scale * correction, -1.0, 1.0)

    def spec(self) -> dict:
        """What a card or ``agent_io.json`` records to rebuild this base."""
        spec: dict[str, Any] = {"base": self.name, "scale": self.scale}
        if self.config:
            spec["config"] = dict(self.config)
        return spec
