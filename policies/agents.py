"""Learned agents as :class:`baselines.base.Policy` objects, and loading their files.

Two formats:

* **Exported agents** (what ``agents/`` ships): a folder with ``policy.pt`` (the SB3
  policy's ``state_dict``, read with ``torch.load(weights_only=True)``: tensors only, no
  code), ``normalization.npz`` (the VecNormalize observation statistics) and ``card.json``
  (algorithm, architecture, sizes, SHA-256 of both files, training facts). Loading
  rebuilds the policy network from the card; a corrupt or mismatched file is a clear
  error.
* **SB3 ``.zip`` files** (checkpoints, ``final_model.zip``, an RL Zoo run's
  ``<env id>.zip``): SB3 unpickles parts of them, which can run code, so they load only
  with an explicit ``trust=True`` (``--trust-model`` on the command line). Their
  observation statistics are looked for where ``sur-train``, SB3's CheckpointCallback and
  the RL Zoo put them (:func:`statistics_candidates`); a model that loads without any
  gets a warning. An RL Zoo run folder (``logs/<algo>/<env id>_<n>/``) loads as its
  ``<env id>.zip``.
"""

from __future__ import annotations

import hashlib
import json
import re
import warnings
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    StringConstraints,
    ValidationError,
    model_validator,
)

from baselines.base import Policy
from policies.algos import UnknownAlgorithm, algorithm, algorithm_of_saved_policy
from policies.memory import FEATURES_PER_POINT, EchoMemoryFeatures
from policies.residual import ResidualBase
from sur_gym.scenarios.errors import validation_lines
from sur_gym.world import observation_columns, observation_layout

AGENTS_DIR = Path(__file__).resolve().parent.parent / "agents"
# residual agents correct SMC-APF's commands (train/residual.py); the plain ones act alone
SHIPPED = {"ppo": "ppo-v7", "sac": "sac-v0", "ppo-residual": "ppo-residual-v0",
           "sac-residual": "sac-residual-v0"}
# earlier agents, loadable by name for reproducing old numbers, not on the leaderboard
ARCHIVED = {"ppo-v0": "ppo-v0", "ppo-v1": "ppo-v1", "ppo-v2": "ppo-v2", "ppo-v3": "ppo-v3",
            "ppo-v4": "ppo-v4", "ppo-v5": "ppo-v5", "ppo-v6": "ppo-v6"}
# shared-parameter multi-robot agents (``sur-train --multi``): the same network and folder
# format, a valid single-robot policy too, but shipped for and evaluated in the
# leaderboard's multi-robot section only (docs/multi.md)
SHIPPED_MULTI = {"ppo-multi": "ppo-multi-v0"}
CARD_SCHEMA = "sur-agent/1"


class AgentLoadError(ValueError):
    """A model file or folder that cannot be used; the message says why."""


# ----- the card --------------------------------------------------------------------------
Sha256 = Annotated[str, StringConstraints(pattern=r"^[0-9a-f]{64}$")]
#: the act-time settings of a card (and of a run's agent_io.json) and their defaults
CARD_INPUTS = {"frame_stack": 1, "action_repeat": 1, "echo_memory": 0, "residual": None,
                "mirror": False, "tie_break": False, "hide_inputs": []}


class ResidualCard(BaseModel):
    model_config = ConfigDict(extra="forbid")
    base: str
    scale: Annotated[float, Strict(), Field(gt=0, le=2)]
    # the base controller's config as trained: dotted paths -> values (policies.residual;
    # null: a field switched off by None)
    config: dict[str, bool | int | float | str | None] | None = None


class AgentCard(BaseModel):
    """What loading believes of ``card.json`` (other keys are training facts, kept
    unread): the checksums of both files are required, the sizes and the act-time settings
    are range-checked, and where the card records its training config
    (``hyperparams``) the act-time settings must agree with it. The card itself carries
    no checksum: it is trusted metadata, held to these checks (docs/robustness.md)."""

    model_config = ConfigDict(extra="allow")
    schema_: Literal["sur-agent/1"] = Field(alias="schema")
    algo: str
    obs_dim: Annotated[int, Strict(), Field(ge=1, le=100_000)]
    action_dim: Literal[3]
    sha256: dict[Literal["policy.pt", "normalization.npz"], Sha256]
    policy_kwargs: dict[str, Any] | None = None
    # act-time settings (None: the default, as older cards wrote them)
    frame_stack: Annotated[int, Strict(), Field(ge=1, le=64)] | None = None
    action_repeat: Annotated[int, Strict(), Field(ge=1, le=20)] | None = None
    echo_memory: Annotated[int, Strict(), Field(ge=0, le=16)] | None = None
    residual: ResidualCard | None = None
    # the network is mirror-equivariant (policies/mirror.py)
    mirror: Annotated[bool, Strict()] | None = None
    # ... and also sees a coin per episode (policies/mirror.py)
    tie_break: Annotated[bool, Strict()] | None = None
    # observation fields the network never saw (zeroed before normalisation)
    hide_inputs: list[str] | None = None
    hyperparams: dict[str, Any] | None = None

    @model_validator(mode="after")
    def _complete_and_consistent(self) -> AgentCard:
        missing = {"policy.pt", "normalization.npz"} - set(self.sha256)
        if missing:
            raise ValueError(f"sha256: no checksum of {sorted(missing)}: the files cannot be "
                             "verified (re-export the agent with train.export)")
        for name in CARD_INPUTS:
            if self.hyperparams is not None and name in self.hyperparams:
                trained = self.hyperparams[name]
                claimed = self.setting(name)
                if isinstance(claimed, ResidualCard) and isinstance(trained, dict):
                    # a pinned base config may be added after training (a later change of
                    # the baseline's defaults), so a config the training did not name is
                    # not a disagreement
                    trained = {k: v for k, v in trained.items() if v is not None}
                    claimed = claimed.model_dump(exclude_none=True)
                    if "config" not in trained:
                        claimed.pop("config", None)
                if (trained if trained is not None else CARD_INPUTS[name]) != claimed:
                    raise ValueError(f"{name}: the card says {claimed!r}, its training config "
                                     f"(hyperparams.{name}) {trained!r}")
        observation_columns(self.setting("hide_inputs"))  # unknown field: a ValueError
        stack = self.setting("frame_stack")
        if self.obs_dim % stack:
            raise ValueError(f"obs_dim {self.obs_dim} is not a whole number of "
                             f"{stack} stacked frames")
        return self

    def setting(self, name: str) -> Any:
        """An act-time setting, its default where the card leaves it out."""
        value = getattr(self, name)
        return CARD_INPUTS[name] if value is None else value


def read_card(card_file: Path) -> AgentCard:
    """The validated card of an agent folder (:class:`AgentLoadError` naming the file)."""
    try:
        data = json.loads(card_file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise AgentLoadError(f"{card_file.parent}: no card.json (not an exported agent "
                             "folder)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as err:
        raise AgentLoadError(f"{card_file}: corrupt JSON ({err})") from None
    if not isinstance(data, dict) or data.get("schema") != CARD_SCHEMA:
        found = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise AgentLoadError(f"{card_file}: schema {found!r}, expected {CARD_SCHEMA!r}")
    try:
        return AgentCard.model_validate(data)
    except ValidationError as err:
        raise AgentLoadError(f"{card_file}: " + "; ".join(validation_lines(err))) from None


def read_normalization(path: Path, frame_width: int) -> dict[str, Any]:
    """``normalization.npz``: mean and var of one frame of inputs (``frame_width``
    values, or both empty: no normalisation), all finite, var >= 0, clip and epsilon
    finite and > 0. Checked here, so that a bad file fails at load and names itself,
    not at the first action."""
    keys = ("mean", "var", "clip_obs", "epsilon")
    try:
        with np.load(path, allow_pickle=False) as npz:  # numbers only, no objects
            missing = [key for key in keys if key not in npz.files]
            data = {key: np.asarray(npz[key], dtype=np.float64) for key in keys
                    if key not in missing}
    except Exception as err:  # numpy raises many types for a bad file
        raise AgentLoadError(f"{path}: cannot read it ({type(err).__name__}: {err})") from None
    if missing:
        raise AgentLoadError(f"{path}: no array {missing[0]!r}")
    mean, var = data["mean"], data["var"]
    problems = []
    if not (mean.shape == var.shape and mean.ndim == 1 and mean.size in (0, frame_width)):
        problems.append(f"mean and var must both have shape ({frame_width},) (or be empty), "
                        f"got {mean.shape} and {var.shape}")
    elif not (np.isfinite(mean).all() and np.isfinite(var).all() and (var >= 0).all()):
        problems.append("mean and var must be finite and var >= 0")
    for key in ("clip_obs", "epsilon"):
        value = data[key]
        if value.shape != () or not (np.isfinite(value) and value > 0):
            problems.append(f"{key} must be one finite number > 0, got {value!r}")
    if problems:
        raise AgentLoadError(f"{path}: " + "; ".join(problems))
    return {"mean": mean if mean.size else None, "var": var if var.size else None,
            "clip_obs": float(data["clip_obs"]), "epsilon": float(data["epsilon"])}


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class SB3Policy(Policy):
    """Deterministic actions of a trained SB3 policy, with its observation normalisation.

    With ``frame_stack`` k > 1 the network sees the last k normalised observations, newest
    last, as SB3's ``VecFrameStack`` gave them in training: ``reset`` clears a robot's
    history to zeros, so its first observation is preceded by k - 1 zero frames.

    With ``action_repeat`` m > 1 (an agent trained at an m times longer control period) a
    robot's action is chosen on its first step after ``reset`` and every m-th step after
    that, and held in between, as the training env held it.

    With ``echo_memory`` k > 0 the network also sees the k nearest points of a sonar point
    map built from the robot's observations (:mod:`policies.memory`), as the training env's
    :class:`~train.memory.EchoMemoryWrapper` appended them (after the coin, if any);
    ``reset`` forgets a robot's map, and every ``act`` folds the observation in.

    With ``residual`` (``{"base": name, "scale": s}``, :mod:`policies.residual`) the network
    also sees the base controller's action (after the memory features) and its output is a
    correction: the action is ``clip(base + s * clip(output, -1, 1), -1, 1)``. ``reset``
    starts the controller afresh for the robots in its mask, and every ``act`` steps it.

    With ``tie_break`` (a mirror-equivariant network, :mod:`policies.mirror`) the network
    also sees a coin, +-1, for the robot's episode, right after the observation (before
    any memory features, as train/run.py appends them): :func:`policies.mirror.fold_coin`
    of the first two observations it acts on after ``reset`` (0 on the first).

    With ``hide_inputs`` (names of observation fields) those columns of the observation
    are zeroed before normalisation, as the training env's
    :class:`~train.vec_env.HiddenInputsWrapper` zeroed them: the network never sees them,
    while the memory, the base controller and the coin read the whole observation.

    A recurrent policy (RecurrentPPO's LSTM, ``ppo_lstm``) keeps each robot's hidden and
    cell state from one network pass to the next; ``reset`` marks the robots in its mask
    as starting an episode, and their next pass gets ``episode_start`` true, which zeroes
    their state first, as RecurrentPPO's rollouts and SB3's ``evaluate_policy`` do. With
    ``action_repeat`` the state moves on only on the steps where an action is chosen (one
    pass per training env step)."""

    def __init__(self, sb3_policy, obs_mean: np.ndarray | None, obs_var: np.ndarray | None,
                 clip_obs: float = 10.0, epsilon: float = 1e-8, name: str = "agent",
                 version: str = "0", n_beams: int = 1, frame_stack: int = 1,
                 action_repeat: int = 1, echo_memory: int = 0,
                 residual: dict | None = None, tie_break: bool = False,
                 hide_inputs: list[str] | tuple[str, ...] = ()):
        super().__init__(n_beams)
        self.tie_break = bool(tie_break)
        try:
            self.hidden_columns = observation_columns(list(hide_inputs), n_beams)
        except ValueError as err:
            raise AgentLoadError(f"{name}: bad hide_inputs ({err})") from None
        self.memory = None
        if echo_memory:
            self.memory = EchoMemoryFeatures(int(echo_memory), n_beams)
        self.residual = None
        if residual:
            try:
                self.residual = ResidualBase(residual["base"], float(residual["scale"]),
                                             residual.get("config"))
            except (KeyError, TypeError, ValueError) as err:
                raise AgentLoadError(f"{name}: bad residual setting {residual!r} ({err})") \
                    from None
        extra = self._extra_inputs()
        self.action_repeat = int(action_repeat)
        if self.action_repeat < 1 or (self.action_repeat > 1 and int(frame_stack) > 1):
            raise AgentLoadError(f"{name}: action_repeat must be >= 1 and cannot be combined "
                                 f"with frame_stack, got {action_repeat} and {frame_stack}")
        if self.tie_break and (self.residual is not None or int(frame_stack) > 1
                               or self.action_repeat > 1):
            raise AgentLoadError(f"{name}: tie_break is the mirror policy's input (beside "
                                 "echo_memory at most): no residual, frame_stack or "
                                 "action_repeat")
        if (self.memory is not None or self.residual is not None) and (
                int(frame_stack) > 1 or self.action_repeat > 1):
            raise AgentLoadError(f"{name}: echo_memory and residual cannot be combined with "
                                 "frame_stack or action_repeat")
        self.name, self.version = name, version
        self.sb3_policy = sb3_policy
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, dtype=np.float64)
        self.obs_std = None if obs_var is None else np.sqrt(np.asarray(obs_var) + epsilon)
        self.clip_obs = float(clip_obs)
        self.frame_stack = int(frame_stack)
        if self.frame_stack < 1:
            raise AgentLoadError(f"{name}: frame_stack must be >= 1, got {frame_stack}")
        expected = int(np.prod(sb3_policy.observation_space.shape))
        if expected != (self.obs_dim + extra) * self.frame_stack:
            raise AgentLoadError(
                f"{name}: the model expects observations of size {expected}, SUR-Obstacles-v0 "
                f"with {n_beams} beam(s), {extra} memory, residual or coin inputs and a stack of "
                f"{self.frame_stack} frame(s) gives {(self.obs_dim + extra) * self.frame_stack}")
        # RecurrentPPO's policy: (layers, 1, hidden) per robot; None for a feed-forward one
        self._lstm_shape = getattr(sb3_policy, "lstm_hidden_state_shape", None)
        if self._lstm_shape is not None and self.frame_stack > 1:
            raise AgentLoadError(f"{name}: a recurrent policy has its own memory: no "
                                 f"frame_stack, got {frame_stack}")
        self._batch = -1  # robots the per-robot memory is sized for
        self._fit_batch(0)

    def _extra_inputs(self) -> int:
        """Inputs after the observation: the coin, then memory features, then the base
        action (the order of train/run.py's ``_with_inputs``)."""
        return ((self.memory.size if self.memory is not None else 0)
                + (3 if self.residual is not None else 0) + int(self.tie_break))

    def _fit_batch(self, n: int) -> None:
        """Per-robot memory for a batch of ``n`` robots; a new batch size starts every
        robot afresh (also when ``act`` comes without ``reset``)."""
        if n == self._batch:
            return
        self._batch = n
        if self.memory is not None:
            self.memory.reset(n=n)
        width = self.obs_dim + self._extra_inputs()
        self._history = np.zeros((n, self.frame_stack, width), dtype=np.float32)
        self._fresh = np.zeros(n, dtype=bool)  # the reset observation is already stacked
        self._held = np.zeros((n, 3))  # action_repeat: the held actions ...
        self._age = np.zeros(n, dtype=np.int64)  # ... and steps since each was chosen
        self._coin = np.zeros(n)  # tie_break: each robot's coin, 0 until it is drawn ...
        self._coin_crc = np.zeros(n, dtype=np.int64)  # ... from the first observations
        self._coin_seen = np.zeros(n, dtype=np.int64)
        if self._lstm_shape is not None:  # [layers, n, hidden], as predict takes them
            layers, _, hidden = self._lstm_shape
            self._lstm = (np.zeros((layers, n, hidden), dtype=np.float32),
                          np.zeros((layers, n, hidden), dtype=np.float32))
            self._start = np.ones(n, dtype=bool)  # episode_start of each robot's next pass

    def reset(self, obs, infos=None, scenarios=None, mask=None) -> None:
        obs = self.check_obs(obs)
        n = len(obs)
        self._fit_batch(n)
        mask = np.ones(n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self._age[mask] = 0  # choose a new action on the next step
        self._coin[mask] = 0.0  # drawn from the first observations act() sees
        self._coin_crc[mask] = 0
        self._coin_seen[mask] = 0
        if self._lstm_shape is not None:  # the next pass zeroes their LSTM state
            self._start[mask] = True
        if self.memory is not None:  # act() folds the first observation in
            self.memory.reset(mask)
        if self.residual is not None:
            self.residual.reset(obs, mask=mask)
        if self.frame_stack > 1:  # (never with a memory, see __init__)
            self._history[mask] = 0.0
            self._history[mask, -1] = self.normalise(obs[mask])
            self._fresh[mask] = True

    def _stacked(self, normalised: np.ndarray) -> np.ndarray:
        n = len(normalised)
        old = ~self._fresh
        self._history[old] = np.roll(self._history[old], -1, axis=1)
        self._history[:, -1] = normalised
        self._fresh[:] = False
        return self._history.reshape(n, -1)

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        """The network's input for the raw ``obs`` (with any appended inputs): the hidden
        columns zeroed, then normalised as in training."""
        if len(self.hidden_columns):
            obs = np.array(obs, dtype=np.float64, copy=True)
            obs[:, self.hidden_columns] = 0.0
        if self.obs_mean is None:
            return obs.astype(np.float32)
        return np.clip((obs - self.obs_mean) / self.obs_std, -self.clip_obs,
                       self.clip_obs).astype(np.float32)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = self.check_obs(obs)
        self._fit_batch(len(obs))
        inputs = [obs]  # then what training appended, in its order (train/run.py)
        if self.tie_break:
            new = self._coin == 0.0
            if new.any():
                from policies.mirror import fold_coin

                self._coin[new], self._coin_crc[new], self._coin_seen[new] = fold_coin(
                    obs[new], self._coin_crc[new], self._coin_seen[new])
            inputs.append(self._coin[:, None])
        if self.memory is not None:
            inputs.append(self.memory.update(obs))
        if self.residual is not None:
            base_action = self.residual.act(obs)
            inputs.append(base_action)
        net_input = self.normalise(np.concatenate(inputs, axis=1))
        if self.frame_stack > 1:
            net_input = self._stacked(net_input)
        if self.action_repeat > 1:
            choose = self._age % self.action_repeat == 0
            if choose.any():
                self._held[choose] = self._predict(net_input[choose], choose)
            self._age += 1
            return self._held.copy()
        if self.residual is not None:
            return self.residual.combine(base_action, self._predict(net_input))
        return self._predict(net_input)

    def _predict(self, net_input: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The network's actions for ``net_input``, the inputs of the robots ``rows`` (a
        mask; default: all), whose LSTM states (if any) move on by this pass."""
        if self._lstm_shape is None:
            actions, _ = self.sb3_policy.predict(net_input, deterministic=True)
        else:
            rows = np.ones(self._batch, dtype=bool) if rows is None else rows
            state = (self._lstm[0][:, rows], self._lstm[1][:, rows])
            actions, (hidden, cell) = self.sb3_policy.predict(
                net_input, state=state, episode_start=self._start[rows], deterministic=True)
            self._lstm[0][:, rows], self._lstm[1][:, rows] = hidden, cell
            self._start[rows] = False
        return np.clip(np.asarray(actions, dtype=np.float64).reshape(len(net_input), 3),
                       -1.0, 1.0)


# ----- loading the safe folder format -----------------------------------------------------
def _spaces(obs_dim: int, action_dim: int):
    from gymnasium import spaces

    return (spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32),
            spaces.Box(-1.0, 1.0, (action_dim,), np.float32))


def load_agent_dir(path: str | Path, name: str | None = None) -> SB3Policy:
    """Load an exported agent folder (safe: tensors and numbers only)."""
    import torch

    path = Path(path)
    card = read_card(path / "card.json")
    for fname, digest in card.sha256.items():
        f = path / fname
        if not f.is_file():
            raise AgentLoadError(f"{path}: missing {fname}")
        if file_sha256(f) != digest:
            raise AgentLoadError(f"{f}: checksum mismatch (corrupt or modified file)")
    obs_space, act_space = _spaces(card.obs_dim, card.action_dim)
    kwargs = dict(card.policy_kwargs or {})
    try:
        cls = algorithm(card.algo).policy_class()
    except UnknownAlgorithm as err:
        raise AgentLoadError(f"{path / 'card.json'}: {err}") from None
    if card.setting("mirror"):
        from policies.mirror import mirror_policy_class

        cls = mirror_policy_class()
        # the network reflects as many memory points as the agent feeds it
        points = kwargs.get("memory_points", 0)
        if points != card.setting("echo_memory"):
            raise AgentLoadError(f"{path / 'card.json'}: policy_kwargs.memory_points "
                                 f"{points!r} and echo_memory {card.setting('echo_memory')} "
                                 "differ (the mirror network reflects the memory's points)")
    try:
        policy = cls(obs_space, act_space, lambda _: 0.0, **kwargs)
    except Exception as err:  # policy_kwargs the policy class does not take
        raise AgentLoadError(f"{path / 'card.json'}: policy_kwargs do not build a "
                             f"{cls.__name__} ({err})") from None
    try:
        state = torch.load(path / "policy.pt", map_location="cpu", weights_only=True)
        policy.load_state_dict(state)
    except Exception as err:  # torch raises many types for a bad file
        raise AgentLoadError(f"{path / 'policy.pt'}: cannot load the weights ({err})") from None
    policy.set_training_mode(False)
    norm = read_normalization(path / "normalization.npz",
                              card.obs_dim // card.setting("frame_stack"))
    residual = card.setting("residual")
    return SB3Policy(policy, norm["mean"], norm["var"], norm["clip_obs"], norm["epsilon"],
                     name=name or str(getattr(card, "name", None) or path.name),
                     version=str(getattr(card, "version", "0")),
                     frame_stack=card.setting("frame_stack"),
                     action_repeat=card.setting("action_repeat"),
                     echo_memory=card.setting("echo_memory"),
                     residual=(residual.model_dump(exclude_none=True) if residual is not None
                               else None),
                     tie_break=card.setting("tie_break"),
                     hide_inputs=card.setting("hide_inputs"))


_ZOO_RUN = re.compile(r"^(?P<env_id>.+)_(?P<exp_id>\d+)$")


def zoo_env_id(folder: Path) -> str | None:
    """The env id of an RL Zoo run folder ``<env id>_<n>`` (rl_zoo3's ``logs/<algo>/``
    layout: the model ``<env id>.zip``, its statistics in ``<env id>/vecnormalize.pkl``),
    or None if ``folder`` is not one."""
    match = _ZOO_RUN.match(folder.name)
    if match and (folder / f"{match['env_id']}.zip").is_file():
        return match["env_id"]
    return None


def statistics_candidates(model_zip: Path) -> list[Path]:
    """Where the VecNormalize statistics of an SB3 ``model_zip`` may be, first match
    wins: a checkpoint's own (SB3's CheckpointCallback: ``<prefix>_vecnormalize_<n>_steps
    .pkl`` beside ``<prefix>_<n>_steps.zip``), ``vecnormalize.pkl`` beside it
    (``sur-train``'s run folder), ``<stem>/vecnormalize.pkl`` (the RL Zoo's
    ``<env id>.zip`` with ``<env id>/``), and in an RL Zoo run folder
    ``<env id>/vecnormalize.pkl`` (for its ``best_model.zip`` and checkpoints, as
    rl_zoo3's enjoy.py reads them)."""
    folder, stem = model_zip.parent, model_zip.stem
    out = []
    checkpoint = re.match(r"^(?P<prefix>.*)_(?P<steps>\d+)_steps$", stem)
    if checkpoint:
        out.append(folder / f"{checkpoint['prefix']}_vecnormalize_{checkpoint['steps']}"
                            "_steps.pkl")
    out += [folder / "vecnormalize.pkl", folder / stem / "vecnormalize.pkl"]
    env_id = zoo_env_id(folder)
    if env_id is not None:
        out.append(folder / env_id / "vecnormalize.pkl")
    return list(dict.fromkeys(out))


def load_agent_file(path: str | Path, trust: bool = False) -> SB3Policy:
    """An exported agent folder, an RL Zoo run folder, or an SB3 ``.zip`` (the last two
    only with ``trust=True``; VecNormalize statistics from :func:`statistics_candidates`,
    a warning if there are none)."""
    path = Path(path)
    if path.is_dir() and not (path / "card.json").is_file():
        env_id = zoo_env_id(path)
        if env_id is not None:  # an RL Zoo run: its final model
            return load_agent_file(path / f"{env_id}.zip", trust=trust)
    if path.is_dir():
        return load_agent_dir(path)
    if not path.exists():
        raise AgentLoadError(f"model file not found: {path}")
    if path.suffix != ".zip":
        raise AgentLoadError(f"{path}: expected an exported agent folder or an SB3 .zip")
    if not trust:
        raise AgentLoadError(f"{path}: SB3 .zip files can run code when loaded; pass "
                             "trust=True (--trust-model) if you trust its origin")
    import pickle
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        saved_module = data["policy_class"]["__module__"]
    except (zipfile.BadZipFile, KeyError, TypeError, json.JSONDecodeError) as err:
        raise AgentLoadError(f"{path}: not a readable SB3 model file ({err})") from None
    # the run's inputs, control period and algorithm, from the run folder
    # (final_model.zip or checkpoints/)
    io = {}
    for io_file in (path.with_name("agent_io.json"), path.parent.parent / "agent_io.json"):
        if io_file.is_file():
            io = json.loads(io_file.read_text())
            break
    try:
        algo = (algorithm(io["algo"]) if "algo" in io
                else algorithm_of_saved_policy(saved_module))
        model = algo.model_class().load(path, device="cpu")
    except UnknownAlgorithm as err:
        raise AgentLoadError(f"{path}: {err}") from None
    except Exception as err:
        raise AgentLoadError(f"{path}: SB3 could not load it ({err})") from None
    mean = var = None
    clip, eps = 10.0, 1e-8
    candidates = statistics_candidates(path)
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        warnings.warn(f"{path}: no observation statistics (VecNormalize) found, looked "
                      f"for {', '.join(str(c) for c in candidates)}: the model acts on raw "
                      "observations, which is wrong if it was trained on normalised ones",
                      UserWarning, stacklevel=2)
    else:
        try:
            with found.open("rb") as f:
                vn = pickle.load(f)  # trusted with the model
            mean, var, clip, eps = vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs, vn.epsilon
        except Exception as err:  # a torn or foreign pickle
            raise AgentLoadError(f"{found}: not readable VecNormalize statistics "
                                 f"({type(err).__name__}: {err})") from None
        if not vn.norm_obs:  # saved by a VecNormalize that left observations alone
            mean = var = None
    memory = int(io.get("echo_memory", 0))
    residual = io.get("residual")
    tie_break = bool(io.get("tie_break", False))
    # a stacked model's input is a whole number of single observations
    single = (observation_layout(1)["sensor_range"].stop + memory * FEATURES_PER_POINT
              + (3 if residual else 0) + int(tie_break))
    frames = max(1, int(np.prod(model.observation_space.shape)) // single)
    return SB3Policy(model.policy, mean, var, clip, eps, name=path.stem, frame_stack=frames,
                     action_repeat=int(io.get("action_repeat", 1)), echo_memory=memory,
                     residual=residual, tie_break=tie_break,
                     hide_inputs=io.get("hide_inputs", ()))


def shipped_agents() -> list[str]:
    """Names of the single-robot agents shipped in ``agents/`` (those whose folder
    exists)."""
    return [name for name, folder in SHIPPED.items() if (AGENTS_DIR / folder).is_dir()]


def training_seeds(name: str) -> tuple[int, list[dict[str, Any]]] | None:
    """(the shipped seed, every seed's row of ``selection.json``) of a shipped agent, as
    ``python -m train.ship`` wrote them: per seed ``seed``, ``selection`` and ``paper``
    (success and collision rates) and, where recorded, ``paper_set`` (what the second set
    was); None if the agent has no such file."""
    folder = AGENTS_DIR / {**SHIPPED, **SHIPPED_MULTI}.get(name, "")
    record, card = folder / "selection.json", folder / "card.json"
    if name not in {**SHIPPED, **SHIPPED_MULTI} or not record.is_file() or not card.is_file():
        return None
    rows = json.loads(record.read_text())
    return int(json.loads(card.read_text())["seed"]), [
        {"seed": int(r["seed"]), "selection": r["selection"], "paper": r["paper"],
         **({"paper_set": str(r["paper_set"])} if "paper_set" in r else {})}
        for r in rows]


def shipped_multi_agents() -> list[str]:
    """Names of the shipped multi-robot (shared-parameter) agents whose folder exists."""
    return [name for name, folder in SHIPPED_MULTI.items() if (AGENTS_DIR / folder).is_dir()]


def load_agent(name: str) -> SB3Policy:
    """A shipped agent by name (``ppo``, ``sac``, ``ppo-multi``) or an archived one
    (``ppo-v0``)."""
    folders = {**SHIPPED, **SHIPPED_MULTI, **ARCHIVED}
    if name not in folders:
        raise AgentLoadError(f"unknown agent {name!r}; shipped agents: {sorted(folders)}")
    folder = AGENTS_DIR / folders[name]
    if not folder.is_dir():
        hint = (" (train one with `sur-train --algo ppo --multi` and copy its export/ "
                "folder there, docs/multi.md)" if name in SHIPPED_MULTI else "")
        raise AgentLoadError(f"agent {name!r} is not shipped in this checkout ({folder})"
                             + hint)
    return load_agent_dir(folder, name=name)
