"""The training distribution: a pool of procedural layouts over difficulty levels.

Generating a layout costs 2-12 ms, more than a hundred env steps, so training draws from
a pool generated once per run (seeded by the run's seed) instead of generating at every
reset. Held-out evaluation uses layouts from other seeds (the eval suites' frozen seeds),
so agents are scored on layouts they never saw.
"""

from __future__ import annotations

import numpy as np

from sur_gym.scenarios import Scenario, ScenarioSource, generate_procedural


class LayoutPool(ScenarioSource):
    def __init__(self, levels: dict[str, float], pool_size: int, seed: int):
        names = sorted(levels)
        weights = np.array([float(levels[k]) for k in names])
        if len(names) == 0 or (weights < 0).any() or weights.sum() <= 0:
            raise ValueError(f"level weights must be >= 0 with a positive sum, got {levels}")
        self.name = "pool(" + ",".join(f"{k}={levels[k]:g}" for k in names) + ")"
        self.level = "pool"
        self._scenario = None
        self.weights = weights / weights.sum()
        rng = np.random.default_rng([seed, 8725])  # disjoint from the eval suites' seeds
        self.pools: list[list[Scenario]] = [
            [generate_procedural(level, rng) for _ in range(pool_size)] if w > 0 else []
            for level, w in zip(names, self.weights)]

    def sample(self, rng: np.random.Generator) -> Scenario:
        level = rng.choice(len(self.pools), p=self.weights)
        pool = self.pools[level]
        return pool[int(rng.integers(len(pool)))]
