"""Training configuration: RL-Zoo-style YAML hyperparameter files, validated on load."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from policies.algos import ALGOS
from policies.residual import load_base
from sur_gym.registration import ENV_IDS, LATEST_ENV_ID
from sur_gym.scenarios import ProceduralLevel, strict_yaml
from sur_gym.scenarios.errors import validation_lines
from sur_gym.world import observation_columns

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
ENV_ID = LATEST_ENV_ID  # the YAML block sur-train reads first, where the file has one


class ConfigError(ValueError):
    pass


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class NormalizeSpec(_Model):
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = Field(10.0, gt=0)
    gamma: float = Field(0.99, gt=0, le=1)


class DistributionSpec(_Model):
    """The training distribution: a weighted mixture of procedural levels."""

    levels: dict[ProceduralLevel, float] = {"medium": 1.0}
    pool_size: int = Field(300, ge=1)
    # fraction of layouts moved next to the surface and walled in (train.distribution)
    tight_fraction: float = Field(0.0, ge=0.0, le=1.0)
    # fraction of layouts whose path bends back on itself (every turn the same way), so
    # that the direction to the target is not a shortcut along the path
    one_way_fraction: float = Field(0.0, ge=0.0, le=1.0)
    # fraction of layouts with their obstacles removed (pure path tracking)
    clear_fraction: float = Field(0.0, ge=0.0, le=1.0)
    # share of resets drawing a perturbed (and half the time mirrored) variant of a paper
    # scenario instead of a procedural layout (train.distribution.paper_like)
    paper_fraction: float = Field(0.0, ge=0.0, lt=1.0)
    # how far those variants' obstacles move across the path, at most (m; along: 0.3 m;
    # None: perturbed's 0.15 m)
    paper_across_m: float | None = Field(None, ge=0.0, le=0.5)
    # half of those variants in a random mean current of up to this speed (m/s; None: the
    # scenario's own current always)
    paper_current_mps: float | None = Field(None, gt=0.0, le=0.3)
    # relative weights of the paper scenarios those variants start from (names of
    # sur_gym.scenarios.SHIPPED_SCENARIOS; one left out weighs 0; None: all alike)
    paper_weights: dict[str, float] | None = None

    @field_validator("paper_weights")
    @classmethod
    def _known_paper_scenarios(cls, weights):
        if weights is None:
            return weights
        from sur_gym.scenarios import SHIPPED_SCENARIOS

        unknown = sorted(set(weights) - set(SHIPPED_SCENARIOS))
        if unknown:
            raise ValueError(f"unknown paper scenario(s) {unknown}; the paper scenarios "
                             f"are {list(SHIPPED_SCENARIOS)}")
        if any(w < 0 for w in weights.values()) or sum(weights.values()) <= 0:
            raise ValueError(f"paper_weights must be >= 0 with a positive sum, got {weights}")
        return weights


class CurriculumStage(_Model):
    """One stage of a curriculum (:mod:`train.curriculum`): ``timesteps`` env steps on
    ``distribution``, with the optimiser at ``learning_rate``."""

    # env steps in this stage; the last stage runs until n_timesteps and gives none
    timesteps: int | None = Field(None, ge=1)
    distribution: DistributionSpec
    # None: the hyperparams' learning_rate
    learning_rate: float | None = Field(None, gt=0)
    # the rate falls linearly from learning_rate to this by the stage's last step
    # (None: it stays)
    final_learning_rate: float | None = Field(None, gt=0)


class PathGateSpec(_Model):
    """No ``reached`` bonus for a target reached off the path (train/path_gate.py): the
    bead looks ``window_m`` of arc ahead and follows a robot within ``radius_m``; it must
    end within ``end_tolerance_m`` of the path's end (m)."""

    window_m: float = Field(4.0, gt=0.0)
    radius_m: float = Field(1.0, gt=0.0)
    end_tolerance_m: float = Field(0.3, gt=0.0)


class ShapingSpec(_Model):
    """Training-only reward terms (train/shaping.py); 0 turns a term off."""

    # per second at 90 deg between the nose and the path tangent (1 - cos of the angle)
    heading_per_s: float = Field(0.0, ge=0.0)
    # None: off (train/path_gate.py)
    path_gate: PathGateSpec | None = None


class PretrainSpec(_Model):
    """DAgger from a teacher policy before RL (train/imitation.py)."""

    teacher: str = "smc-apf"  # a baseline or agent name (policies.load_policy)
    rounds: int = Field(4, ge=0)  # DAgger rounds after the teacher-driven round 0
    steps_per_round: int = Field(50_000, ge=1)  # robot steps collected per round
    teacher_mix: float = Field(0.2, ge=0.0, le=1.0)  # teacher-driven share in rounds >= 1
    epochs: int = Field(10, ge=1)  # passes over all labels after each round
    batch_size: int = Field(512, ge=1)
    learning_rate: float = Field(1e-3, gt=0)
    # the exploration noise RL starts with around the imitated action: PPO's Gaussian
    # log standard deviation is set to it, SAC's state-dependent one fitted to it (None:
    # PPO keeps log_std_init, SAC's stays untrained)
    log_std: float | None = -1.2
    # during RL, imitation minibatch steps on the pretraining labels before every rollout
    # (train.imitation.KeepImitating; 0: off), with a learning rate decaying to 0 over
    # keep_decay_steps RL steps
    keep_batches: int = Field(0, ge=0)
    keep_decay_steps: int = Field(1_000_000, ge=1)


class ResidualSpec(_Model):
    """A learned correction on top of a classical controller (train/residual.py)."""

    # a baseline that acts on the observation alone: smc-apf, pid or fc (not aco, whose
    # reset needs the map)
    base: str = "smc-apf"
    # the correction's reach: the action is clip(base + scale * correction, -1, 1)
    scale: float = Field(0.5, gt=0.0, le=2.0)
    # the controller's config changed at these dotted paths (None: its defaults)
    config: dict[str, bool | int | float | str] | None = None


class TrainConfig(_Model):
    policy: str = "MlpPolicy"
    n_envs: int = Field(16, ge=1)
    n_timesteps: int = Field(ge=1)
    normalize: NormalizeSpec = NormalizeSpec()
    # the policy sees this many consecutive (normalised) observations, newest last
    # (SB3's VecFrameStack): a memory of the single range beam's recent readings
    frame_stack: int = Field(1, ge=1, le=64)
    # a mirror-equivariant policy (policies/mirror.py; PPO, on the observation and any
    # echo_memory points; no residual or frame_stack)
    mirror: bool = False
    # with mirror: the policy also sees a coin (+-1) drawn at each episode start, which the
    # reflection negates, so that an exactly symmetric state has a side to take
    # (train/mirror.py); the exported agent draws its own
    tie_break: bool = False
    # with tie_break: one network pass instead of two, on the observation reflected into
    # the coin's frame (policies/mirror.py); as equivariant, half the arithmetic
    canonical: bool = False
    distribution: DistributionSpec = DistributionSpec()
    # stages of training distributions one after another by env step (train/curriculum.py),
    # instead of one distribution; [] : none
    curriculum: list[CurriculumStage] = []
    # the policy also sees this many nearest points of a sonar point map built from
    # its observations (train/memory.py); 0: off
    echo_memory: int = Field(0, ge=0, le=16)
    # observation fields (names of sur_gym.world.observation_layout) the network never
    # sees: zeroed under VecNormalize in training (train/vec_env.HiddenInputsWrapper) and
    # by the exported agent; the coin, a memory or a base controller still read them
    hide_inputs: list[str] = []
    # the policy chooses an action every this many control steps of the env and holds it
    # in between (frame skip). Training runs the env at a control period of
    # action_repeat * 0.1 s with as many 0.1 s integration substeps, which is the same
    # motion; the exported agent holds its actions itself on the 0.1 s env.
    action_repeat: int = Field(1, ge=1, le=20)
    # keyword arguments of the training env (e.g. reward shaping: safety_band_m); the
    # env validates them. The held-out evaluation uses the env's defaults (with the
    # control period of action_repeat).
    env_kwargs: dict[str, Any] = {}
    # training-only reward shaping added to the env's reward (train/shaping.py)
    shaping: ShapingSpec = ShapingSpec()
    # imitation of a teacher policy before RL (train/imitation.py); None: RL from scratch
    pretrain: PretrainSpec | None = None
    # RL steps with the actor frozen while the critic learns the starting behaviour's values
    # (train.imitation.FreezeActor): for runs that start from a good actor (pretrain,
    # --init-from) and a critic that knows nothing
    freeze_actor_steps: int = Field(0, ge=0)
    # the policy corrects a classical controller's action instead of acting alone
    # (train/residual.py); None: a plain policy
    residual: ResidualSpec | None = None
    hyperparams: dict[str, Any] = {}

    @field_validator("hide_inputs")
    @classmethod
    def _known_fields(cls, names: list[str]) -> list[str]:
        observation_columns(names)  # a ValueError naming the unknown field
        return names

    @model_validator(mode="after")
    def _one_curriculum(self) -> TrainConfig:
        if not self.curriculum:
            return self
        if "distribution" in self.model_fields_set:
            raise ValueError("give either distribution or curriculum (each stage has its "
                             "own distribution)")
        *earlier, last = self.curriculum
        if any(stage.timesteps is None for stage in earlier):
            raise ValueError("curriculum: every stage but the last needs timesteps")
        if last.timesteps is not None:
            raise ValueError("curriculum: the last stage runs until n_timesteps; give it "
                             "no timesteps")
        if sum(stage.timesteps for stage in earlier) >= self.n_timesteps:
            raise ValueError(f"curriculum: the stages before the last take "
                             f"{sum(stage.timesteps for stage in earlier)} steps, not fewer "
                             f"than n_timesteps ({self.n_timesteps})")
        if any(stage.learning_rate is not None or stage.final_learning_rate is not None
               for stage in self.curriculum) \
                and not isinstance(self.hyperparams.get("learning_rate", 0.0), (int, float)):
            raise ValueError("curriculum: a stage's learning_rate needs a numeric "
                             "hyperparams learning_rate")
        return self

    def stages(self) -> list[tuple[int, DistributionSpec, float | None]]:
        """``(first env step, distribution, learning rate or None)`` of every stage; one
        stage (``distribution``, from step 0) without a curriculum."""
        if not self.curriculum:
            return [(0, self.distribution, None)]
        starts = np.cumsum([0] + [s.timesteps for s in self.curriculum[:-1]])
        return [(int(start), s.distribution, s.learning_rate)
                for start, s in zip(starts, self.curriculum)]

    def learning_rate_plan(self) -> list[tuple[float | None, float | None, int]]:
        """``(learning rate or None, final rate or None, the step after the stage's last)``
        of every stage (:func:`train.curriculum.curriculum_callback`)."""
        stages = self.stages()
        ends = [start for start, _, _ in stages[1:]] + [self.n_timesteps]
        finals = [s.final_learning_rate for s in self.curriculum] or [None]
        return [(rate, final, end) for (_, _, rate), final, end in zip(stages, finals, ends)]

    def with_pool_size(self, most: int) -> TrainConfig:
        """This config with at most ``most`` layouts per level in every stage's pool."""
        def capped(d: DistributionSpec) -> DistributionSpec:
            return d.model_copy(update={"pool_size": min(d.pool_size, most)})
        return self.model_copy(update={
            "distribution": capped(self.distribution),
            "curriculum": [s.model_copy(update={"distribution": capped(s.distribution)})
                           for s in self.curriculum]})


#: The env's default control period (SUR-Obstacles-v0's dt_s, the sensor's 10 Hz).
BASE_DT_S = 0.1


def control_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """Env arguments for the policy's control period: ``action_repeat`` control steps of
    0.1 s become one step of ``action_repeat * 0.1`` s integrated in as many substeps."""
    if cfg.action_repeat == 1:
        return {}
    return {"dt_s": cfg.action_repeat * BASE_DT_S, "substeps": cfg.action_repeat}


#: options that assume a feed-forward policy, refused for a recurrent algorithm (ppo_lstm),
#: and why; echo_memory, residual and action_repeat only add inputs or hold actions and work
_FEED_FORWARD_ONLY = {
    "mirror": "the mirror-equivariant network is a feed-forward PPO policy",
    "tie_break": "the coin is an input of the mirror network",
    "frame_stack": "the LSTM is the policy's memory; stacked frames are not supported beside it",
    "pretrain": "DAgger fits the actor to single observations, without the LSTM's state",
}


def _read_blocks(algo: str, path: str | Path | None) -> tuple[Path, Any]:
    path = Path(path) if path else HYPERPARAMS_DIR / f"{algo}.yml"
    try:
        data = strict_yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"hyperparameter file not found: {path}") from None
    except (OSError, UnicodeDecodeError, RecursionError) as err:  # a folder, binary, deep
        raise ConfigError(f"{path}: cannot read the hyperparameter file ({err})") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {strict_yaml.one_line(err)}") from None
    return path, data


def config_env_id(algo: str, path: str | Path | None = None,
                  env_id: str | None = None) -> str:
    """The env a run of ``path`` (default: the shipped file for ``algo``) trains on:
    ``env_id`` if given, else :data:`ENV_ID` if the file has a block for it, else the
    newest env version it has a block for (a file written for an older version keeps
    training on it, as its comments say)."""
    return env_id if env_id is not None else _newest_block(*_read_blocks(algo, path))


def _newest_block(path: Path, data: Any) -> str:
    present = [e for e in ENV_IDS if isinstance(data, dict) and e in data]
    if ENV_ID in present:
        return ENV_ID
    if not present:
        raise ConfigError(f"{path}: no block for any env id of {list(ENV_IDS)}")
    return present[-1]


def load_config(algo: str, path: str | Path | None = None,
                env_id: str | None = None) -> TrainConfig:
    """The ``env_id`` block of ``path`` (default: the shipped file for ``algo``; env id
    default: :func:`config_env_id`)."""
    path, data = _read_blocks(algo, path)
    env_id = env_id if env_id is not None else _newest_block(path, data)
    if not isinstance(data, dict) or env_id not in data:
        raise ConfigError(f"{path}: no block for env id {env_id!r}")
    try:
        cfg = TrainConfig.model_validate(data[env_id])
    except ValidationError as err:
        raise ConfigError(f"{path} [{env_id}]: " + "; ".join(validation_lines(err))) from None
    entry = ALGOS.get(str(algo).lower())
    used = {"mirror": cfg.mirror, "tie_break": cfg.tie_break,
            "frame_stack": cfg.frame_stack > 1, "pretrain": cfg.pretrain is not None}
    refused = [f"{name} ({why})" for name, why in _FEED_FORWARD_ONLY.items() if used[name]]
    if entry is not None and entry.recurrent and refused:
        raise ConfigError(f"{path} [{env_id}]: {algo}'s policy is recurrent (an LSTM); it "
                          f"cannot be used with {'; '.join(refused)}")
    if cfg.action_repeat > 1 and {"dt_s", "substeps"} & set(cfg.env_kwargs):
        raise ConfigError(f"{path} [{env_id}]: action_repeat sets the control period; do not "
                          "also give env_kwargs dt_s or substeps")
    # frame_stack and action_repeat change what one policy step sees or spans; each works
    # alone, and echo_memory, pretrain and residual assume neither (one 0.1 s step, one
    # observation)
    # the mirror network reflects the observation, the coin and the memory's points
    # (policies/mirror.py); a base action or stacked frames it has no reflection for
    if cfg.mirror and (cfg.residual is not None or cfg.frame_stack > 1
                       or cfg.policy != "MlpPolicy"
                       or cfg.hyperparams.get("use_sde")):
        raise ConfigError(f"{path} [{env_id}]: mirror needs the MlpPolicy on the observation "
                          "(with the coin and echo_memory if set): no residual, frame_stack "
                          "or use_sde")
    if cfg.tie_break and not cfg.mirror:
        raise ConfigError(f"{path} [{env_id}]: tie_break is an input of the mirror-equivariant "
                          "policy: it needs mirror: true")
    if cfg.canonical and not cfg.tie_break:
        raise ConfigError(f"{path} [{env_id}]: canonical reflects the observation into the "
                          "coin's frame: it needs tie_break: true")
    plain = [name for name, used in (("echo_memory", cfg.echo_memory > 0),
                                     ("pretrain", cfg.pretrain is not None),
                                     ("residual", cfg.residual is not None)) if used]
    step = [name for name, used in (("frame_stack", cfg.frame_stack > 1),
                                    ("action_repeat", cfg.action_repeat > 1)) if used]
    if len(step) > 1 or (step and plain):
        raise ConfigError(f"{path} [{env_id}]: {' and '.join(plain + step)} cannot be "
                          "combined")
    # the teacher acts on the observations under VecNormalize, where they are hidden
    if cfg.pretrain is not None and cfg.hide_inputs:
        raise ConfigError(f"{path} [{env_id}]: pretrain and hide_inputs cannot be combined "
                          "(the teacher would not see the hidden fields)")
    # imitation would fit the correction to the teacher's whole action
    if cfg.pretrain is not None and cfg.residual is not None:
        raise ConfigError(f"{path} [{env_id}]: pretrain and residual cannot be combined")
    if cfg.residual is not None:

        try:
            load_base(cfg.residual.base, cfg.residual.config)
        except ValueError as err:
            raise ConfigError(f"{path} [{env_id}]: {err}") from None
    return cfg
