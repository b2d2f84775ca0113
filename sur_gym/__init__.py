"""sur-gym: a benchmark for 3-D path following with obstacle avoidance by a bioinspired
spherical underwater robot. ``import sur_gym`` registers ``SUR-Obstacles-v0``."""

from sur_gym.registration import ENV_IDS, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENV_IDS", "register_envs", "__version__"]
