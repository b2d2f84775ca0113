"""A curriculum as data: the YAML's ``curriculum`` stages, one after another by env step.

Each stage is a training distribution (a :class:`train.distribution.LayoutPool`) and
optionally a learning rate. :class:`Curriculum` is the env's scenario source: robots draw
their next layout from the current stage's pool at every reset, so a switch takes effect
episode by episode, not by rebuilding the env (the VecNormalize statistics, the replay
buffer and the optimiser carry on). :func:`curriculum_callback` moves the stage when the
model's step count passes a stage's first step, also on ``--resume``.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np

from sur_gym.scenarios import Scenario, ScenarioSource
from train.distribution import LayoutPool


class Curriculum(ScenarioSource):
    """Layout pools in stages: ``pools[k]`` from env step ``starts_step[k]`` on."""

    def __init__(self, pools: Sequence[LayoutPool], starts_step: Sequence[int]):
        if len(pools) != len(starts_step) or not pools or starts_step[0] != 0 \
                or any(b <= a for a, b in zip(starts_step, starts_step[1:])):
            raise ValueError(f"a curriculum needs one pool per stage and first steps "
                             f"0 < ... increasing, got {list(starts_step)}")
        self.name = "curriculum(" + " > ".join(p.name for p in pools) + ")"
        self.level = "curriculum"
        self._scenario = None
        self.pools = list(pools)
        self.starts_step = [int(s) for s in starts_step]
        self.stage = 0

    def stage_at(self, step: int) -> int:
        """The stage that env step ``step`` belongs to."""
        return bisect.bisect_right(self.starts_step, step) - 1

    def sample(self, rng: np.random.Generator) -> Scenario:
        return self.pools[self.stage].sample(rng)


def curriculum_callback(source: Curriculum,
                        plan: Sequence[tuple[float | None, float | None, int]]):
    """An SB3 callback that keeps ``source.stage`` at the model's step count and sets the
    stage's learning rate. ``plan`` per stage (``TrainConfig.learning_rate_plan``): its
    rate (``None``: the model's own, from its hyperparameters), its final rate (``None``:
    none) and the step after its last; a stage with a final rate lowers its rate linearly
    to it, set anew after every rollout (SB3 reads the rate when the update starts)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.utils import FloatSchedule

    class CurriculumStep(BaseCallback):
        def _on_training_start(self) -> None:
            # the hyperparameters' own rate (a loaded model keeps it as learning_rate)
            self._own_schedule = FloatSchedule(self.model.learning_rate)
            self._follow(force=True)

        def _on_step(self) -> bool:
            self._follow()
            return True

        def _on_rollout_end(self) -> None:
            self._follow(force=plan[source.stage][1] is not None)

        def rate_now(self, stage: int) -> float | None:
            """The stage's rate at the model's step (None: the model's own)."""
            rate, final, end = plan[stage]
            if final is None:
                return rate
            start = source.starts_step[stage]
            first = rate if rate is not None else float(self.model.learning_rate)
            done = min(max((self.model.num_timesteps - start) / max(end - start, 1), 0.0), 1.0)
            return first + (final - first) * done

        def _follow(self, force: bool = False) -> None:
            stage = source.stage_at(self.model.num_timesteps)
            if stage == source.stage and not force:
                return
            source.stage = stage
            rate = self.rate_now(stage)
            self.model.lr_schedule = (self._own_schedule if rate is None
                                      else FloatSchedule(rate))
            self.logger.record("curriculum/stage", stage)

    return CurriculumStep()


def training_source(cfg, seed: int) -> LayoutPool | Curriculum:
    """The scenario source a run trains on: the config's layout pool, or a
    :class:`Curriculum` of one pool per stage (every stage's pool seeded by the run's seed,
    so that a stage's levels share their layouts with earlier stages')."""
    stages = cfg.stages()
    # every other field of the distribution is a keyword of LayoutPool of the same name
    pools = [LayoutPool(d.levels, d.pool_size, seed,
                        **d.model_dump(exclude={"levels", "pool_size"}))
             for _, d, _ in stages]
    if len(pools) == 1:
        return pools[0]
    return Curriculum(pools, [start for start, _, _ in stages])
