"""Pretraining from a teacher policy before RL: DAgger into the SB3 policy network.

A fresh PPO or SAC model starts from a random network. Here it first learns to imitate a
*teacher* (any :class:`baselines.base.Policy`, by default the paper's SMC-APF) on the
training distribution, with DAgger (Ross, Gordon and Bagnell, AISTATS 2011):

1. round 0: the teacher drives; its observations and actions are recorded;
2. rounds 1..k: the student (the network's deterministic action) drives, with
   probability ``teacher_mix`` per step the teacher's action instead; the teacher labels
   every visited observation with the action it would take. Labels from the states the
   student reaches are what teach it to recover from its own mistakes;
3. after every round the network is fitted to all the labels so far (mean squared error
   of its deterministic action).

The teacher keeps its own memory (sonar points, filters) of the observations it sees, so
it labels the student's trajectory as it would have acted there. The rollouts run through
the training env's wrappers (``VecNormalize`` in training mode), so that the observation
and return statistics RL starts with are those of the teacher's and student's states.
Teacher steps are not RL steps: the record (``pretrain.json``, the model card) counts them.

Then RL trains as usual. An actor pretrained this way meets a critic that knows nothing;
:class:`FreezeActor` (the config's ``freeze_actor_steps``) keeps the actor fixed for the
first RL steps so that the critic learns the pretrained behaviour's values before the
policy gradient moves it. :class:`KeepImitating` (``keep_batches``) goes on fitting the
actor to the labels during RL, with a decaying learning rate.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import unwrap_vec_normalize

from policies import load_policy
from policies.algos import algorithm_of_model


def _actor_parameters(model) -> list:
    """The parameters that choose actions (not the critic's)."""
    policy = model.policy
    if hasattr(policy, "actor"):  # SAC
        return list(policy.actor.parameters())
    params = list(policy.mlp_extractor.policy_net.parameters())
    lstm = getattr(policy, "lstm_actor", None)  # RecurrentPPO's actor LSTM (ppo_lstm)
    if lstm is not None:
        params += list(lstm.parameters())
    params += list(policy.action_net.parameters())
    log_std = getattr(policy, "log_std", None)  # a Parameter for PPO's Gaussian
    if log_std is not None and getattr(log_std, "requires_grad", None) is not None:
        params.append(log_std)
    return params


def _deterministic_action(model, obs_t):
    """The network's deterministic action (before clipping to the action bounds)."""
    policy = model.policy
    if hasattr(policy, "actor"):  # SAC: tanh-squashed mean
        return policy.actor(obs_t, deterministic=True)
    return policy.get_distribution(obs_t).distribution.mean


class Dataset:
    """Imitation labels: original observations and the teacher's actions."""

    def __init__(self):
        self.obs: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self._joined: tuple[np.ndarray, np.ndarray] | None = None

    def add(self, obs: np.ndarray, actions: np.ndarray) -> None:
        self.obs.append(np.asarray(obs, dtype=np.float32).copy())
        self.actions.append(np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0))
        self._joined = None

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if self._joined is None:  # joined once per change (KeepImitating samples often)
            self._joined = np.concatenate(self.obs), np.concatenate(self.actions)
        return self._joined

    def __len__(self) -> int:
        return len(self.arrays()[0]) if self.obs else 0

    def save(self, path) -> None:
        obs, actions = self.arrays()
        np.savez(path, obs=obs, actions=actions)

    @classmethod
    def load(cls, path) -> Dataset:
        with np.load(path) as f:
            data = cls()
            data.add(f["obs"], f["actions"])
        return data


def collect(model, env, teacher, n_steps: int, teacher_mix: float,
            rng: np.random.Generator, data: Dataset) -> dict[str, float]:
    """Drive ``env`` (the training wrapper chain, an SB3 VecEnv) for ``n_steps`` robot
    steps, with the teacher's action at probability ``teacher_mix`` per robot and step and
    the student's otherwise; append (original observation, teacher action) to ``data``.
    An off-policy model (SAC) also gets every transition in its replay buffer, as SB3
    would have stored it. Returns the episodes' success rate and count."""
    import torch

    buffer = None if algorithm_of_model(model).on_policy else model.replay_buffer
    normalize = unwrap_vec_normalize(env)
    n = env.num_envs

    def original(obs):  # what the env gave, before VecNormalize
        return normalize.get_original_obs() if normalize is not None else obs

    def seen(raw):  # the teacher sees the env's observation (without memory features)
        return raw[:, :teacher.obs_dim]

    obs = env.reset()
    raw = original(obs)
    teacher.reset(seen(raw))
    successes, episodes, steps = 0, 0, 0
    while steps < n_steps:
        label = np.asarray(teacher.act(seen(raw)), dtype=np.float64)
        data.add(raw, label)
        with torch.no_grad():
            student = _deterministic_action(model, torch.as_tensor(obs, dtype=torch.float32))
        student = np.clip(student.numpy(), -1.0, 1.0)
        use_teacher = rng.uniform(size=n) < teacher_mix
        actions = np.where(use_teacher[:, None], label, student)
        obs, rewards, dones, infos = env.step(actions.astype(np.float32))
        previous, raw = raw, original(obs)
        if buffer is not None:
            _store(buffer, normalize, previous, raw, actions, rewards, dones, infos)
        steps += n
        if dones.any():
            teacher.reset(seen(raw), mask=dones)
            for i in np.flatnonzero(dones):
                episodes += 1
                successes += bool(infos[i].get("is_success", False))
    return {"episodes": episodes, "success_rate": successes / max(episodes, 1)}


def _store(buffer, normalize, obs, next_obs, actions, rewards, dones, infos) -> None:
    """A transition in an SB3 replay buffer, as ``OffPolicyAlgorithm._store_transition``
    stores it: original (unnormalised) observations and rewards, the terminal observation
    as the next one of an episode that ended, time-outs flagged through ``infos``."""
    next_obs = next_obs.copy()
    if normalize is not None:
        rewards = normalize.get_original_reward()
    for i in np.flatnonzero(dones):
        final = infos[i]["terminal_observation"]
        next_obs[i] = normalize.unnormalize_obs(final) if normalize is not None else final
    buffer.add(obs, next_obs, actions, rewards, dones, infos)


def _imitation_loss(model, obs_t, act_t, log_std: float | None):
    """Mean squared error of the deterministic action; for SAC's state-dependent noise
    (without gSDE) also of its log standard deviation against ``log_std``, so that RL
    starts with a small noise around the imitated action, not an untrained one."""
    import torch

    loss = torch.mean((_deterministic_action(model, obs_t) - act_t) ** 2)
    actor = getattr(model.policy, "actor", None)
    if log_std is not None and actor is not None and not actor.use_sde:
        _, predicted, _ = actor.get_action_dist_params(obs_t)
        loss = loss + torch.mean((predicted - log_std) ** 2)
    return loss


def fit(model, data: Dataset, normalize, epochs: int, batch_size: int,
        learning_rate: float, rng: np.random.Generator, log_std: float | None = None) -> float:
    """Fit the network's deterministic action to the labels (MSE; see
    :func:`_imitation_loss`), observations normalised with the current statistics;
    returns the last epoch's mean loss."""
    import torch

    obs_t, act_t = _tensors(data, normalize)
    params = _actor_parameters(model)
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    loss_mean = float("nan")
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(obs_t)))
        batches = [order[s:s + batch_size] for s in range(0, len(order), batch_size)]
        loss_mean = _steps(model, obs_t, act_t, batches, optimizer, params, log_std)
    return loss_mean


def _tensors(data: Dataset, normalize, rows: np.ndarray | None = None):
    """The labels (``rows`` of them, default all) as tensors, observations normalised."""
    import torch

    obs, actions = data.arrays()
    if rows is not None:
        obs, actions = obs[rows], actions[rows]
    if normalize is not None:
        obs = normalize.normalize_obs(obs)
    return (torch.as_tensor(obs, dtype=torch.float32),
            torch.as_tensor(actions, dtype=torch.float32))


def _steps(model, obs_t, act_t, batches, optimizer, params, log_std) -> float:
    """One optimiser step of the imitation loss per index batch; the mean loss."""
    import torch

    model.policy.set_training_mode(True)
    total, count = 0.0, 0
    for idx in batches:
        loss = _imitation_loss(model, obs_t[idx], act_t[idx], log_std)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        optimizer.step()
        total, count = total + loss.item() * len(idx), count + len(idx)
    model.policy.set_training_mode(False)
    return total / max(count, 1)


def pretrain(model, env, spec, seed: int) -> tuple[dict[str, Any], Dataset]:
    """DAgger from ``spec.teacher`` into ``model``'s actor on ``env`` (see the module
    docstring). ``spec`` is a :class:`train.config.PretrainSpec`. Returns the record a run
    keeps (``pretrain.json``) and the labels."""
    import torch


    teacher = load_policy(spec.teacher)
    normalize = unwrap_vec_normalize(env)
    rng = np.random.default_rng([seed, 3141])
    data = Dataset()
    rounds = []
    started = time.time()
    for k in range(spec.rounds + 1):
        mix = 1.0 if k == 0 else spec.teacher_mix
        stats = collect(model, env, teacher, spec.steps_per_round, mix, rng, data)
        loss = fit(model, data, normalize, spec.epochs, spec.batch_size, spec.learning_rate,
                   rng, spec.log_std)
        rounds.append({"round": k, "teacher_mix": mix, "labels": len(data),
                       "loss": round(loss, 5), **stats})
        print(f"[pretrain] round {k}: teacher share {mix:.2f}, {len(data)} labels, loss "
              f"{loss:.4f}, success while collecting {stats['success_rate']:.2f} "
              f"({stats['episodes']} episodes)", flush=True)
    if spec.log_std is not None and isinstance(getattr(model.policy, "log_std", None),
                                               torch.nn.Parameter):
        with torch.no_grad():  # PPO's exploration noise around the imitated action
            model.policy.log_std.fill_(spec.log_std)
    return {"teacher": spec.teacher, "rounds": rounds,
            "teacher_env_steps": len(data),  # whole vector steps, so at least
            # (rounds + 1) x steps_per_round
            "wall_time_s": round(time.time() - started, 1)}, data


class KeepImitating(BaseCallback):
    """Keeps the actor near the teacher during RL (an anchor in the spirit of DAPG,
    Rajeswaran et al., RSS 2018; Nair et al., ICRA 2018 for off-policy learners): before
    every rollout (PPO: every ``n_steps``; SAC: every ``train_freq`` steps),
    ``spec.keep_batches`` minibatch steps of the imitation loss on the pretraining labels,
    at a learning rate that decays linearly from ``spec.learning_rate`` to 0 over
    ``spec.keep_decay_steps`` RL steps."""

    def __init__(self, data: Dataset, spec, seed: int):
        super().__init__()
        self.data, self.spec = data, spec
        self.rng = np.random.default_rng([seed, 2718])
        self.optimizer = None

    def _on_rollout_start(self) -> None:
        import torch

        share = 1.0 - self.model.num_timesteps / max(self.spec.keep_decay_steps, 1)
        params = [p for p in _actor_parameters(self.model) if p.requires_grad]
        if share <= 0 or not params:  # decayed, or the actor is frozen
            return
        if self.optimizer is None:
            self.optimizer = torch.optim.Adam(_actor_parameters(self.model))
        for group in self.optimizer.param_groups:
            group["lr"] = self.spec.learning_rate * share
        size, count = self.spec.batch_size, self.spec.keep_batches
        rows = self.rng.integers(len(self.data), size=size * count)
        obs_t, act_t = _tensors(self.data, unwrap_vec_normalize(self.model.get_env()), rows)
        batches = [torch.arange(k * size, (k + 1) * size) for k in range(count)]
        loss = _steps(self.model, obs_t, act_t, batches, self.optimizer, params,
                      self.spec.log_std)
        self.logger.record("pretrain/keep_loss", loss)
        self.logger.record("pretrain/keep_lr", self.spec.learning_rate * share)

    def _on_step(self) -> bool:
        return True


class FreezeActor(BaseCallback):
    """Keeps the actor's parameters fixed until the model has trained ``until_steps``
    steps (the critic learns meanwhile); a resumed run past that point trains both."""

    def __init__(self, until_steps: int):
        super().__init__()
        self.until_steps = int(until_steps)
        self.frozen = False

    def _set(self, frozen: bool) -> None:
        for p in _actor_parameters(self.model):
            p.requires_grad_(not frozen)
        self.frozen = frozen

    def _on_training_start(self) -> None:
        self._set(self.model.num_timesteps < self.until_steps)

    def _on_step(self) -> bool:  # before the update that follows (PPO's and SAC's)
        if self.frozen and self.model.num_timesteps >= self.until_steps:
            self._set(False)
        return True
