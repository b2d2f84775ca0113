"""``sur_multi_v0``: several SURs in one world, PettingZoo's conventions.

```python
from sur_gym import multi_v0

env = multi_v0.parallel_env(scenario="multi_swap4")   # ParallelEnv
aec = multi_v0.env(scenario="multi_swap4")            # AEC (parallel_to_aec)
```

The environment is :class:`sur_gym.envs.multi_v0_env.SURMultiParallelEnv` (agents,
spaces, rewards, what happens to a robot that left: its docstring and docs/multi.md).
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from sur_gym.envs.multi_v0_env import MultiRobotCore, SURMultiParallelEnv

__all__ = ["MultiRobotCore", "SURMultiParallelEnv", "env", "parallel_env"]


def parallel_env(**kwargs: Any) -> SURMultiParallelEnv:
    """The ``ParallelEnv`` (arguments: see :class:`SURMultiParallelEnv`)."""
    return SURMultiParallelEnv(**kwargs)


def env(**kwargs: Any):
    """The AEC env: :func:`parallel_env` through PettingZoo's ``parallel_to_aec``
    (agents act in turn; the world steps once all live agents have acted)."""
    return parallel_to_aec(SURMultiParallelEnv(**kwargs))
