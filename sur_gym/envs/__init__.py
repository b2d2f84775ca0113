"""Gymnasium faces of the simulation core; each version keeps its own file."""

from sur_gym.envs.sur_obstacles_v0 import SURObstaclesEnv, SURObstaclesVectorEnv

__all__ = ["SURObstaclesEnv", "SURObstaclesVectorEnv"]
