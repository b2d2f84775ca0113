# PPO hyperparameters, RL-Zoo style: keyed by env id; anchors share blocks.
# Read by `sur-train --algo ppo` (train/config.py validates every key).
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.99}

SUR-Obstacles-v0:
  <<: *common
  distribution:
    levels: {easy: 0.3, medium: 0.5, hard: 0.2}  # procedural levels and their weights
    pool_size: 300  # pre-generated layouts per level (held-out eval uses other seeds)
    tight_fraction: 0.5  # near the surface, walls drawn in (the paper's pool conditions)
  n_envs: 16
  n_timesteps: 4000000
  # frame_stack (SB3 VecFrameStack) is available but off: with 8 frames the policy's
  # action noise collapsed twice as fast and no run had learned anything at 0.6M steps
  # (see agents/ppo-v0/card.md)
  hyperparams:
    n_steps: 256
    batch_size: 512
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: 3.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -0.5}

# v1: a curriculum in two stages (train/curriculum.py; docs/training.md, Results, v1).
# Stage 1, 5M steps: mostly easy layouts, a tenth without obstacles, so that reaching the
# target is found before the harder layouts. Stage 2: the full mixture with half the
# layouts in the paper's tight pool conditions, at a lower learning rate. 256 robots x 128
# steps, minibatches of 4096, 8 epochs, 128 x 128: per wall time it learned faster than
# 1024 robots x 32 steps x 4 or 10 epochs with 64 x 64 networks at 2-3x the steps/s
# (docs/training.md, Throughput); gamma 0.995.
SUR-Obstacles-v1:
  <<: *common
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, gamma: 0.995}
  curriculum:
    - timesteps: 5000000
      learning_rate: 3.0e-4
      distribution:
        levels: {easy: 0.7, medium: 0.3}
        pool_size: 300
        tight_fraction: 0.3
        clear_fraction: 0.1
    - learning_rate: 2.0e-4
      distribution:
        levels: {easy: 0.2, medium: 0.5, hard: 0.3}
        pool_size: 300
        tight_fraction: 0.5
        clear_fraction: 0.05
  n_envs: 256
  n_timesteps: 12000000
  hyperparams:
    n_steps: 128
    batch_size: 4096
    n_epochs: 8
    gamma: 0.995
    gae_lambda: 0.95
    learning_rate: 2.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [128, 128], vf: [128, 128]}, log_std_init: -0.5}
